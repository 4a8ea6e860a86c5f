//! `patrol`: serves the HTTP API by default; see `patrol --help`.

fn main() -> anyhow::Result<()> {
    patrol::cli::main()
}
