//! The patrol console: a web page at `/` and `/console/` to draw a
//! boundary, plan, play simulations back, run the analyses and export.
//!
//! The page is plain HTML, CSS and ES modules compiled into the binary
//! (`src/http/console/`); nothing is fetched from elsewhere, and a content
//! security policy of `'self'` holds the page to this origin. It calls only
//! the documented `/v1` API, with the API key its user types in, so the
//! service's API keys and TLS apply to its calls as to any client's. The
//! page itself holds no secret, and it answers without an API key (a
//! browser cannot send one when it navigates); a TLS client certificate,
//! when the service asks for one, is still required.

use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

use crate::error::ServiceError;
use crate::service::AppState;

/// One file of the page.
struct Asset {
    name: &'static str,
    content_type: &'static str,
    body: &'static str,
}

/// One of the files in `src/http/console/`, compiled in.
macro_rules! asset {
    ($name:literal, $content_type:literal) => {
        Asset {
            name: $name,
            content_type: $content_type,
            body: include_str!(concat!("console/", $name)),
        }
    };
}

/// Every file the page is made of, under `/console/`; the page first.
const ASSETS: &[Asset] = &[
    asset!("index.html", "text/html; charset=utf-8"),
    asset!("console.css", "text/css; charset=utf-8"),
    asset!("app.js", "text/javascript; charset=utf-8"),
    asset!("api.js", "text/javascript; charset=utf-8"),
    asset!("map.js", "text/javascript; charset=utf-8"),
    asset!("charts.js", "text/javascript; charset=utf-8"),
    asset!("playback.js", "text/javascript; charset=utf-8"),
    asset!("exports.js", "text/javascript; charset=utf-8"),
    asset!("favicon.svg", "image/svg+xml"),
];

/// The page's content security policy: its own scripts, styles and calls
/// only; images also from `data:` and `blob:` (the canvas and downloads).
const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'self'; style-src 'self'; \
     img-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; form-action 'none'; \
     frame-ancestors 'none'";

/// The paths the page answers on (besides `/console/{file}`), which need
/// no API key.
const PAGE_PATHS: &[&str] = &["/", "/console", "/console/"];

/// Whether `path` is one of the console's: answered without an API key.
pub fn serves(path: &str) -> bool {
    PAGE_PATHS.contains(&path)
        || path
            .strip_prefix("/console/")
            .is_some_and(|name| ASSETS.iter().any(|a| a.name == name))
}

/// The console's routes.
pub fn routes() -> Router<AppState> {
    PAGE_PATHS
        .iter()
        .fold(Router::new(), |router, path| router.route(path, get(index)))
        .route("/console/{name}", get(asset))
}

async fn index() -> Response {
    serve(&ASSETS[0])
}

async fn asset(Path(name): Path<String>) -> Result<Response, ServiceError> {
    ASSETS
        .iter()
        .find(|a| a.name == name)
        .map(serve)
        .ok_or_else(|| ServiceError::NotFound {
            path: format!("/console/{}", name.chars().take(200).collect::<String>()),
        })
}

fn serve(asset: &Asset) -> Response {
    let mut response = asset.body.into_response();
    let headers = response.headers_mut();
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(asset.content_type),
    );
    // Revalidated on every load, so a new binary's page is the one shown.
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    headers.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CONTENT_SECURITY_POLICY),
    );
    headers.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    headers.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_asset_is_named_once_and_the_page_links_only_them() {
        let mut names: Vec<_> = ASSETS.iter().map(|a| a.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), ASSETS.len());
        // Every module the page imports is one of the assets.
        for a in ASSETS.iter().filter(|a| a.name.ends_with(".js")) {
            for line in a.body.lines().filter(|l| l.starts_with("import ")) {
                let target = line
                    .rsplit_once("\"./")
                    .and_then(|(_, rest)| rest.split_once('"'))
                    .map(|(name, _)| name)
                    .unwrap_or_else(|| panic!("{}: import without a local path: {line}", a.name));
                assert!(
                    ASSETS.iter().any(|b| b.name == target),
                    "{} imports {target}, which is not served",
                    a.name
                );
            }
        }
    }

    /// The media types listed in `exports.js`'s `const name = [...]`.
    fn listed(name: &str) -> Vec<String> {
        let exports = ASSETS.iter().find(|a| a.name == "exports.js").unwrap().body;
        let constants: std::collections::HashMap<&str, &str> = exports
            .lines()
            .filter_map(|l| l.strip_prefix("const "))
            .filter_map(|l| l.split_once(" = "))
            .filter_map(|(k, v)| Some((k, v.split_once("type: \"")?.1.split_once('"')?.0)))
            .collect();
        let start = exports
            .find(&format!("export const {name} = ["))
            .unwrap_or_else(|| panic!("no {name} in exports.js"));
        let list = &exports[start..];
        let list = &list[list.find('[').unwrap() + 1..list.find("];").unwrap()];
        let mut types = Vec::new();
        let mut rest = list;
        while !rest.trim().is_empty() {
            rest = rest.trim_start_matches([' ', '\n', ',']);
            if let Some(object) = rest.strip_prefix('{') {
                let end = object.find('}').unwrap();
                let ty = object[..end].split_once("type: \"").unwrap().1;
                types.push(ty.split_once('"').unwrap().0.to_owned());
                rest = &object[end + 1..];
            } else if !rest.is_empty() {
                let end = rest.find(',').unwrap_or(rest.len());
                let constant = rest[..end].trim();
                types.push(constants[constant].to_owned());
                rest = &rest[end..];
            }
        }
        types
    }

    #[test]
    fn the_page_offers_every_format_the_api_does() {
        use crate::render::{FLEET_SIMULATION_FORMATS, PLAN_FORMATS, SIMULATION_FORMATS};
        for (name, offered) in [
            ("PLAN_FORMATS", PLAN_FORMATS),
            ("SIMULATION_FORMATS", SIMULATION_FORMATS),
            ("FLEET_SIMULATION_FORMATS", FLEET_SIMULATION_FORMATS),
        ] {
            let mut served: Vec<String> =
                offered.iter().map(|f| f.media_type().to_owned()).collect();
            let mut page = listed(name);
            served.sort();
            page.sort();
            assert_eq!(page, served, "{name}");
        }
    }

    #[test]
    fn the_page_paths_are_served_and_others_are_not() {
        assert!(serves("/"));
        assert!(serves("/console/"));
        assert!(serves("/console/app.js"));
        assert!(!serves("/console/../v1/plans"));
        assert!(!serves("/v1/plans"));
        assert!(!serves("/console/missing.js"));
    }
}
