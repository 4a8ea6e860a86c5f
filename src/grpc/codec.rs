//! The protobuf codec of every `patrol.v1` call: prost's, with buffers sized
//! for what each call holds.
//!
//! tonic gives every call a decoding and an encoding buffer of 8 KiB when it
//! starts, and keeps both for the call's life. A `Patrol` session is a call
//! that lives as long as its robot patrols, mostly idle, and its messages
//! are small (a progress report is a few bytes, a batch of the default
//! window about a kilobyte): its buffers start at [`SESSION_BUFFER`] and
//! grow when a larger message comes, as tonic grows any buffer, so that ten
//! thousand idle sessions do not hold 160 MiB of buffers for nothing. The
//! other calls keep tonic's default.

use std::any::TypeId;
use std::marker::PhantomData;

use tonic::codec::{BufferSettings, Codec};
use tonic_prost::{ProstCodec, ProstDecoder, ProstEncoder};

use super::pb;

/// The first size of a `Patrol` session's decoding and encoding buffers, in
/// bytes.
pub const SESSION_BUFFER: usize = 1024;

/// tonic's own default for how much a streaming response gathers before
/// it is written.
const YIELD_THRESHOLD: usize = 32 * 1024;

/// The codec the generated stubs use (`build.rs` names it): prost's, with
/// [`buffers`] chosen by message type.
#[derive(Debug, Clone)]
pub struct SizedProstCodec<T, U> {
    _messages: PhantomData<(T, U)>,
}

impl<T, U> Default for SizedProstCodec<T, U> {
    fn default() -> Self {
        Self {
            _messages: PhantomData,
        }
    }
}

impl<T, U> Codec for SizedProstCodec<T, U>
where
    T: prost::Message + Send + 'static,
    U: prost::Message + Default + Send + 'static,
{
    type Encode = T;
    type Decode = U;
    type Encoder = ProstEncoder<T>;
    type Decoder = ProstDecoder<U>;

    fn encoder(&mut self) -> Self::Encoder {
        ProstCodec::<T, U>::raw_encoder(buffers::<T>())
    }

    fn decoder(&mut self) -> Self::Decoder {
        ProstCodec::<T, U>::raw_decoder(buffers::<U>())
    }
}

/// The buffers of a call that encodes or decodes messages of type `M`:
/// small for a `Patrol` session's, on either side of the call, tonic's
/// default for the rest.
pub fn buffers<M: 'static>() -> BufferSettings {
    let session = [
        TypeId::of::<pb::PatrolRequest>(),
        TypeId::of::<pb::PatrolResponse>(),
    ];
    if session.contains(&TypeId::of::<M>()) {
        BufferSettings::new(SESSION_BUFFER, YIELD_THRESHOLD)
    } else {
        BufferSettings::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_session_s_messages_get_small_buffers_and_others_tonic_s() {
        let session = buffers::<pb::PatrolResponse>();
        let other = buffers::<pb::PlanResponse>();
        let small = format!("{:?}", BufferSettings::new(SESSION_BUFFER, YIELD_THRESHOLD));
        assert_eq!(format!("{session:?}"), small);
        assert_eq!(format!("{:?}", buffers::<pb::PatrolRequest>()), small);
        assert_eq!(
            format!("{other:?}"),
            format!("{:?}", BufferSettings::default())
        );
    }
}
