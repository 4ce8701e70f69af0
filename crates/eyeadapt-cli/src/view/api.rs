//! The viewer's routes, and the checks every request passes first: the method (GET, HEAD), the Host header (the
//! server's own name and port: a page of another site that rebinds its name to 127.0.0.1 sends its own), the
//! Origin where one is sent, and the token. Then:
//!
//! | route | answer |
//! |---|---|
//! | `/` | the page |
//! | `/app.js`, `/style.css` | its script and style |
//! | `/api/files` | the files: index, name, size, log-average luminance (JSON) |
//! | `/api/render?file=I&OPTIONS` | the PNG `eyeadapt map` writes (with `t` and `before`: `simulate --at t`) |
//! | `/api/pixel?file=I&x=X&y=Y&OPTIONS` | one pixel of that render: scene and adaptation luminance, mesopic factor (JSON) |
//! | `/api/exposure?file=I&stops=S&OPTIONS` | a plain exposure of the file (PNG) |
//! | `/api/plot?name=N&display_adaptation=L` | a chart of `validate`: `tvi`, `light`, `curves_dark`, `curves_light` (SVG) |
//! | `/api/cancel?client=C&seq=N` | page `C` no longer wants its renders before `N`: a running exact filter stops (204) |
//!
//! OPTIONS are the command line's, named as its long options with `_` for `-` (`scene_luminance=0.05` is
//! `--scene-luminance 0.05`; a switch is on alone or as `=true`, `acuity` and `acuity=true` both `--acuity`, and off
//! as `=false` or left out), parsed by clap into the commands' own arguments ([`Options`]): one definition, the
//! same checks and messages. An option that names a file is refused: only the files of the command line are
//! read, by their index.

use super::http::{Head, Response};
use super::options::Options;
use super::render::{Failure, Renderer, Ticket};
use crate::validate::Plot;
use clap::{CommandFactory, FromArgMatches};
use serde::Serialize;
use std::path::PathBuf;
use std::sync::OnceLock;

/// Query keys that are not options: the token, the file, a render's ticket, the probe's pixel, the exposure.
const RESERVED: [&str; 8] = ["token", "file", "client", "seq", "x", "y", "stops", "name"];
/// The most query parameters a request may have.
const MAX_PARAMS: usize = 64;

/// A long option of [`Options`].
struct Long {
    /// Its name, as the command line's (`scene-luminance`).
    name: String,
    /// Whether its value is a path (which a query may not give).
    path: bool,
    /// Whether it is a switch, taking no value (`--acuity`).
    switch: bool,
}

/// The long options of [`Options`].
fn longs() -> &'static [Long] {
    static LONGS: OnceLock<Vec<Long>> = OnceLock::new();
    LONGS.get_or_init(|| {
        let path = std::any::TypeId::of::<PathBuf>();
        Options::command()
            .get_arguments()
            .filter(|a| !a.is_positional())
            .filter_map(|a| {
                a.get_long().map(|l| Long {
                    name: l.to_string(),
                    path: a.get_value_parser().type_id() == path,
                    switch: !a.get_action().takes_values(),
                })
            })
            .collect()
    })
}

/// The options of [`Options`] that a query may give: every long option whose value is not a path.
#[cfg(test)]
fn allowed() -> Vec<String> {
    longs().iter().filter(|l| !l.path).map(|l| l.name.clone()).collect()
}

/// A query, decoded: its parameters in order.
struct Query(Vec<(String, String)>);

impl Query {
    fn parse(text: &str) -> Result<Self, Response> {
        let pairs: Vec<(String, String)> =
            form_urlencoded::parse(text.as_bytes()).take(MAX_PARAMS + 1).map(|(k, v)| (k.into(), v.into())).collect();
        if pairs.len() > MAX_PARAMS {
            return Err(Response::error(400, &format!("more than {MAX_PARAMS} parameters")));
        }
        Ok(Self(pairs))
    }

    /// The one value of `key`; a key given twice is an error.
    fn one(&self, key: &str) -> Result<Option<&str>, Response> {
        let mut found = self.0.iter().filter(|(k, _)| k == key).map(|(_, v)| v.as_str());
        match (found.next(), found.next()) {
            (v, None) => Ok(v),
            _ => Err(Response::error(400, &format!("{key}: given twice"))),
        }
    }

    fn required(&self, key: &str) -> Result<&str, Response> {
        self.one(key)?.ok_or_else(|| Response::error(400, &format!("{key}: missing")))
    }

    /// The options as a command line after `path`, sorted (the same options give the same text, the key of the
    /// renders kept), and that text.
    fn options(&self, path: &std::path::Path) -> Result<(Options, String), Response> {
        let mut argv: Vec<String> = Vec::new();
        for (key, value) in self.0.iter().filter(|(k, _)| !RESERVED.contains(&k.as_str())) {
            let long = key.replace('_', "-");
            let plain =
                !long.is_empty() && long.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-');
            if !plain {
                return Err(Response::error(400, &format!("'{key}' is not an option name")));
            }
            match longs().iter().find(|l| l.name == long) {
                Some(l) if l.path => {
                    return Err(Response::error(
                        400,
                        &format!("{key}: names a file; the viewer reads only the files on its command line"),
                    ))
                }
                // A switch: on alone or as `=true`, off as `=false` (the same render as without it).
                Some(l) if l.switch => match value.as_str() {
                    "" | "true" => argv.push(format!("--{long}")),
                    "false" => {}
                    _ => {
                        return Err(Response::error(
                            400,
                            &format!("{key}: a switch is {key} or {key}=true, or {key}=false for off, not '{value}'"),
                        ))
                    }
                },
                _ => argv.push(if value.is_empty() { format!("--{long}") } else { format!("--{long}={value}") }),
            }
        }
        argv.sort();
        let key = argv.join("\u{0}");
        let mut line: Vec<std::ffi::OsString> = vec![path.as_os_str().to_owned()];
        line.extend(argv.into_iter().map(Into::into));
        let parsed = Options::command()
            .color(clap::ColorChoice::Never)
            .try_get_matches_from(line)
            .and_then(|mut m| Options::from_arg_matches_mut(&mut m));
        match parsed {
            Ok(o) => Ok((o, key)),
            Err(e) => Err(Response::error(400, &clap_message(&e))),
        }
    }
}

/// clap's message without its usage line and hint, the option named as the query names it.
fn clap_message(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let lines: Vec<&str> = text
        .lines()
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with("tip:"))
        .map(str::trim)
        .collect();
    let message = query_names(&lines.join(" "));
    let message = message.strip_prefix("error: ").unwrap_or(&message).to_string();
    if e.kind() == clap::error::ErrorKind::UnknownArgument {
        format!("{message} (options are those of eyeadapt map and simulate, named with _ for -: scene_luminance)")
    } else {
        message
    }
}

/// clap's names of options (`'--scene-luminance <L>'`, `--before`) as the query names them (`'scene_luminance'`,
/// `before`): the page's user never typed a command line.
fn query_names(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(at) = rest.find("--") {
        out.push_str(&rest[..at]);
        let after = &rest[at + 2..];
        let end = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '-')).unwrap_or(after.len());
        if end == 0 {
            out.push_str("--");
            rest = after;
            continue;
        }
        out.push_str(&after[..end].replace('-', "_"));
        // A value placeholder after the name (`--t <DURATION>`) is clap's usage, not the query's.
        let tail = &after[end..];
        rest = match tail
            .strip_prefix(' ')
            .filter(|t| t.starts_with('<'))
            .and_then(|t| t.find('>').map(|i| &t[i + 1..]))
        {
            Some(past) => past,
            None => tail,
        };
    }
    out.push_str(rest);
    out
}

/// What the page is told of each file.
#[derive(Serialize, Clone)]
pub struct FileInfo {
    /// Its place on the command line.
    pub index: usize,
    /// Its name (the last part of its path).
    pub name: String,
    /// Size in pixels.
    pub width: usize,
    /// Size in pixels.
    pub height: usize,
    /// Log-average luminance of the scene as calibrated without options, cd/m².
    pub log_average_cd_m2: f32,
    /// Where that calibration came from, in words.
    pub calibration: String,
}

/// What the pixel probe answers.
#[derive(Serialize)]
struct Pixel {
    x: usize,
    y: usize,
    scene_cd_m2: f32,
    adaptation_cone_cd_m2: f32,
    adaptation_rod_cd_m2: f32,
    mesopic: f32,
}

/// The page, with the token written into its links.
const INDEX_HTML: &str = include_str!("page/index.html");
/// The page's fields whose value is an option's default, by the placeholder written in their place.
const PAGE_DEFAULTS: [(&str, &str); 3] =
    [("__FOV__", "fov"), ("__GLARE_AGE__", "glare_age"), ("__GLARE_PIGMENT__", "glare_pigment")];

/// The default of option `id` as the command line has it (`--help` shows it).
fn default_of(id: &str) -> String {
    Options::command()
        .get_arguments()
        .find(|a| a.get_id() == id)
        .and_then(|a| a.get_default_values().first().map(|v| v.to_string_lossy().into_owned()))
        .unwrap_or_default()
}
const APP_JS: &str = include_str!("page/app.js");
const STYLE_CSS: &str = include_str!("page/style.css");

/// The server's state: who may ask, for what.
pub struct App {
    /// The secret of the URL.
    pub token: String,
    /// The port listened on (the Host header must name it).
    pub port: u16,
    /// The files.
    pub files: Vec<FileInfo>,
    /// Their paths, in the same order.
    pub paths: Vec<PathBuf>,
    /// Renders.
    pub renderer: Renderer,
}

/// Equal bytes, compared in a time that does not depend on where they differ.
fn same_secret(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

impl App {
    /// Whether `host` (a Host header) names this server: `127.0.0.1:PORT` or `localhost:PORT`.
    fn own_host(&self, host: &str) -> bool {
        let Some((name, port)) = host.rsplit_once(':') else { return false };
        (name == "127.0.0.1" || name.eq_ignore_ascii_case("localhost")) && port == self.port.to_string()
    }

    /// The answer to `head`.
    pub fn respond(&self, head: &Head) -> Response {
        self.checked(head).unwrap_or_else(|r| r)
    }

    fn checked(&self, head: &Head) -> Result<Response, Response> {
        if head.method != "GET" && head.method != "HEAD" {
            return Err(Response::error(405, "only GET and HEAD").with("Allow", "GET, HEAD".into()));
        }
        match head.header("host")? {
            Some(h) if self.own_host(h) => {}
            Some(h) => {
                return Err(Response::error(
                    421,
                    &format!("this server answers to 127.0.0.1:{} only, not '{h}'", self.port),
                ))
            }
            None => return Err(Response::error(400, "no Host header")),
        }
        if let Some(origin) = head.header("origin")? {
            let own = origin.strip_prefix("http://").is_some_and(|h| self.own_host(h));
            if !own {
                return Err(Response::error(403, "requests from other sites are refused"));
            }
        }
        let query = Query::parse(head.query())?;
        match query.one("token")? {
            Some(t) if same_secret(t, &self.token) => {}
            _ => return Err(Response::error(403, "the token of the URL the viewer printed is missing or wrong")),
        }
        match head.path() {
            "/" | "/index.html" => Ok(Response::ok("text/html; charset=utf-8", self.page())),
            "/app.js" => Ok(Response::ok("text/javascript; charset=utf-8", APP_JS.as_bytes().to_vec())),
            "/style.css" => Ok(Response::ok("text/css; charset=utf-8", STYLE_CSS.as_bytes().to_vec())),
            "/api/files" => Ok(json(&self.files)),
            "/api/render" => self.render(&query),
            "/api/pixel" => self.pixel(&query),
            "/api/exposure" => self.exposure(&query),
            "/api/plot" => self.plot(&query),
            "/api/cancel" => self.cancel(&query),
            other => Err(Response::error(404, &format!("{other}: no such page"))),
        }
    }

    /// The page, with the token in its links and the command line's defaults in the fields that have them.
    fn page(&self) -> Vec<u8> {
        let mut page = INDEX_HTML.replace("__TOKEN__", &self.token);
        for (placeholder, id) in PAGE_DEFAULTS {
            page = page.replace(placeholder, &default_of(id));
        }
        page.into_bytes()
    }

    /// The index of the `file` parameter, checked against the list.
    fn file(&self, query: &Query) -> Result<usize, Response> {
        let text = query.required("file")?;
        let n = self.files.len();
        let index: usize = text.parse().map_err(|_| {
            Response::error(400, &format!("file: '{text}' is not an index into the viewer's files (0 to {})", n - 1))
        })?;
        if index >= n {
            return Err(Response::error(404, &format!("file: no file {index} (the viewer has {n}: 0 to {})", n - 1)));
        }
        Ok(index)
    }

    fn render(&self, query: &Query) -> Result<Response, Response> {
        let index = self.file(query)?;
        let (options, key) = query.options(&self.paths[index])?;
        let ticket = match (query.one("client")?, query.one("seq")?) {
            (Some(client), Some(seq)) => Some(ticket(client, seq)?),
            (None, None) => None,
            _ => return Err(Response::error(400, "client and seq go together")),
        };
        let r = self.renderer.render(index, &options, &key, ticket).map_err(failure)?;
        Ok(Response::ok("image/png", r.png.clone())
            .with("Server-Timing", format!("render;dur={:.1}", r.ms))
            .with("X-Image-Size", format!("{}x{}", r.width, r.height)))
    }

    /// A page that asked for a newer picture while two were being made, or that was closed: its renders before
    /// `seq` are not wanted.
    fn cancel(&self, query: &Query) -> Result<Response, Response> {
        if let Some(key) = query.0.iter().map(|(k, _)| k).find(|k| !["token", "client", "seq"].contains(&k.as_str())) {
            return Err(Response::error(400, &format!("{key}: not an option of cancel (client and seq are)")));
        }
        self.renderer.note(&ticket(query.required("client")?, query.required("seq")?)?);
        Ok(Response::ok("text/plain; charset=utf-8", Vec::new()).status(204))
    }

    fn pixel(&self, query: &Query) -> Result<Response, Response> {
        let index = self.file(query)?;
        let (options, key) = query.options(&self.paths[index])?;
        let coordinate = |name: &str| -> Result<usize, Response> {
            let text = query.required(name)?;
            text.parse().map_err(|_| Response::error(400, &format!("{name}: '{text}' is not a pixel coordinate")))
        };
        let (x, y) = (coordinate("x")?, coordinate("y")?);
        let r = self.renderer.render(index, &options, &key, None).map_err(failure)?;
        if x >= r.width || y >= r.height {
            return Err(Response::error(400, &format!("({x}, {y}) is outside the {}x{} picture", r.width, r.height)));
        }
        let at = y * r.width + x;
        let cone = r.cone.values()[at];
        Ok(json(&Pixel {
            x,
            y,
            scene_cd_m2: r.scene_luminance(at),
            adaptation_cone_cd_m2: cone,
            adaptation_rod_cd_m2: r.rod.values()[at],
            mesopic: eyeadapt_model::mesopic::mesopic_factor(cone),
        }))
    }

    fn exposure(&self, query: &Query) -> Result<Response, Response> {
        let index = self.file(query)?;
        let (options, _) = query.options(&self.paths[index])?;
        let stops = match query.one("stops")? {
            None => 0.0,
            Some(text) => match text.parse::<f32>() {
                Ok(s) if s.is_finite() && s.abs() <= 30.0 => s,
                _ => return Err(Response::error(400, &format!("stops: '{text}' is not a number from -30 to 30"))),
            },
        };
        let png = self.renderer.exposure(index, &options, stops).map_err(failure)?;
        Ok(Response::ok("image/png", png))
    }

    fn plot(&self, query: &Query) -> Result<Response, Response> {
        let name = query.required("name")?;
        let Some(&(plot, _)) = Plot::ALL.iter().find(|(_, n)| *n == name) else {
            let names: Vec<&str> = Plot::ALL.iter().map(|(_, n)| *n).collect();
            return Err(Response::error(404, &format!("name: no chart '{name}' (there are {})", names.join(", "))));
        };
        let l_da = match query.one("display_adaptation")? {
            None => eyeadapt_model::display::DEFAULT_ADAPTATION,
            Some(text) => text
                .parse::<f32>()
                .map_err(|_| Response::error(400, &format!("display_adaptation: '{text}' is not a number")))?,
        };
        if let Some((key, _)) =
            query.0.iter().find(|(k, _)| !["token", "name", "display_adaptation"].contains(&k.as_str()))
        {
            return Err(Response::error(400, &format!("{key}: not an option of the charts (display_adaptation is)")));
        }
        let svg = self.renderer.plot(plot, l_da).map_err(failure)?;
        Ok(Response::ok("image/svg+xml", svg.as_bytes().to_vec()))
    }
}

fn json<T: Serialize>(value: &T) -> Response {
    match serde_json::to_vec(value) {
        Ok(body) => Response::ok("application/json", body),
        Err(e) => Response::error(500, &format!("JSON: {e}")),
    }
}

/// A page's ticket from the query's `client` and `seq`.
fn ticket<'a>(client: &'a str, seq: &str) -> Result<Ticket<'a>, Response> {
    if client.is_empty() || client.len() > 64 {
        return Err(Response::error(400, "client: 1 to 64 characters"));
    }
    let seq = seq.parse().map_err(|_| Response::error(400, &format!("seq: '{seq}' is not a number")))?;
    Ok(Ticket { client, seq })
}

fn failure(f: Failure) -> Response {
    match f {
        Failure::Options(m) => Response::error(400, &m),
        Failure::File(m) => Response::error(422, &m),
        // Not an error for the page (a browser logs every 4xx as one): nothing to show, a newer picture comes.
        Failure::Superseded => Response::ok("text/plain; charset=utf-8", Vec::new()).status(204),
        Failure::Busy => Response::error(503, "busy: too many renders waiting").with("Retry-After", "1".into()),
        Failure::Internal(m) => Response::error(500, &m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const TOKEN: &str = "0123456789abcdef0123456789abcdef";
    const PORT: u16 = 8123;

    /// A viewer of one small made scene (8x6, a ramp), answering without a socket.
    fn app() -> &'static App {
        static APP: OnceLock<(tempfile::TempDir, App)> = OnceLock::new();
        &APP.get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let path = dir.path().join("ramp.exr");
            let pixels = (0..48).map(|i| [0.01 * (i as f32 + 1.0).powi(2); 3]).collect();
            eyeadapt_io::write_exr(&path, &eyeadapt_model::Frame::new(8, 6, pixels).unwrap(), None).unwrap();
            let info = FileInfo {
                index: 0,
                name: "ramp.exr".into(),
                width: 8,
                height: 6,
                log_average_cd_m2: 1.0,
                calibration: String::new(),
            };
            let paths = vec![path];
            let app = App {
                token: TOKEN.into(),
                port: PORT,
                files: vec![info],
                renderer: Renderer::new(paths.clone()),
                paths,
            };
            (dir, app)
        })
        .1
    }

    fn get(target: &str) -> Response {
        let headers = vec![("host".to_string(), format!("127.0.0.1:{PORT}"))];
        app().respond(&Head { method: "GET".into(), target: target.into(), headers })
    }

    #[test]
    fn no_option_of_a_render_names_a_file() {
        // A path option added to ModelArgs or InputArgs would be refused by `allowed`; this lists what is left.
        let path = std::any::TypeId::of::<PathBuf>();
        let paths: Vec<String> = Options::command()
            .get_arguments()
            .filter(|a| !a.is_positional() && a.get_value_parser().type_id() == path)
            .map(|a| a.get_id().to_string())
            .collect();
        assert!(paths.is_empty(), "{paths:?}");
        assert!(allowed().iter().any(|a| a == "scene-luminance") && allowed().iter().any(|a| a == "t"));
        assert!(!allowed().iter().any(|a| a == "inputs"), "the file is the server's to give");
    }

    #[test]
    fn the_same_options_in_any_order_are_one_render() {
        let a = Query::parse("file=0&scene_luminance=2&filter=exact&token=x").unwrap();
        let b = Query::parse("filter=exact&token=x&scene_luminance=2&file=0").unwrap();
        let p = std::path::Path::new("f.exr");
        assert_eq!(a.options(p).unwrap().1, b.options(p).unwrap().1);
        let c = Query::parse("file=0&scene_luminance=3&filter=exact").unwrap();
        assert_ne!(a.options(p).unwrap().1, c.options(p).unwrap().1);
    }

    #[test]
    fn a_switch_is_on_alone_or_true_and_off_false_or_left_out() {
        let p = std::path::Path::new("f.exr");
        let key = |q: &str| Query::parse(q).unwrap().options(p).map(|(o, k)| (o.model.acuity, o.model.glare, k));
        let on = key("acuity&glare=true").unwrap();
        assert!(on.0 && on.1);
        assert_eq!(key("acuity=true&glare").unwrap().2, on.2, "the same render");
        let off = key("acuity=false&glare=false").unwrap();
        assert!(!off.0 && !off.1);
        assert_eq!(off.2, key("").unwrap().2, "off is the render without it");
        let Err(bad) = key("acuity=yes") else { panic!("acuity=yes is not a switch's value") };
        assert_eq!(bad.status, 400);
        assert!(String::from_utf8_lossy(&bad.body).contains("acuity=true"), "{:?}", bad.body);
        // A switch's value is not mistaken for an option's: fov still takes its number.
        assert!(key("fov=90&acuity=true").is_ok() && key("fov=true").is_err());
    }

    #[test]
    fn the_page_has_the_command_lines_defaults_in_its_fields() {
        let page = String::from_utf8(get(&format!("/?token={TOKEN}")).body).unwrap();
        let field =
            |id: &str| page.split(&format!("id=\"{id}\"")).nth(1).unwrap().split('>').next().unwrap().to_string();
        assert!(field("fov").contains(&format!("value=\"{}\"", eyeadapt_model::fov::DEFAULT_FOV_DEGREES)), "{page}");
        assert!(field("glare-age").contains(&format!("value=\"{}\"", eyeadapt_model::glare::DEFAULT_AGE)));
        assert!(field("glare-pigment").contains(&format!("value=\"{}\"", eyeadapt_model::glare::DEFAULT_PIGMENT)));
        assert!(!page.contains("__"), "every placeholder is filled");
    }

    #[test]
    fn a_render_of_the_made_scene_is_a_png() {
        let r = get(&format!("/api/render?token={TOKEN}&file=0&scene_luminance=0.5"));
        assert_eq!(r.status, 200, "{}", String::from_utf8_lossy(&r.body));
        assert!(r.body.starts_with(b"\x89PNG"));
    }

    #[test]
    fn a_cancelled_page_gets_no_older_render() {
        assert_eq!(get(&format!("/api/cancel?token={TOKEN}&client=p&seq=7")).status, 204);
        // A render the page asked for before it cancelled is skipped (204, no picture); a later one is made.
        let render = |seq: u64| get(&format!("/api/render?token={TOKEN}&file=0&client=p&seq={seq}&fov=33")).status;
        assert_eq!((render(6), render(7)), (204, 200));
        for bad in ["client=p", "seq=3", "client=&seq=3", "client=p&seq=x", "client=p&seq=3&fov=2"] {
            assert_eq!(get(&format!("/api/cancel?token={TOKEN}&{bad}")).status, 400, "{bad}");
        }
    }

    /// Query values: numbers of every size and sign, words, durations, empty, and percent-encoded bytes.
    fn value() -> impl Strategy<Value = String> {
        prop_oneof![
            any::<f32>().prop_map(|v| v.to_string()),
            (-1e3f64..1e3).prop_map(|v| v.to_string()),
            Just(String::new()),
            "[a-z0-9.%/+-]{0,12}",
            prop::sample::select(vec![
                "fast", "exact", "clip", "shoulder", "pq", "hlg", "paper", "fitted", "1m", "5", "true", "false"
            ])
            .prop_map(str::to_string),
        ]
    }

    fn key() -> impl Strategy<Value = String> {
        let known: Vec<String> =
            allowed().iter().map(|k| k.replace('-', "_")).chain(RESERVED.map(String::from)).collect();
        prop_oneof![4 => prop::sample::select(known), 1 => "[ -~]{0,10}"]
    }

    fn target() -> impl Strategy<Value = String> {
        let path = prop_oneof![
            prop::sample::select(vec![
                "/",
                "/api/render",
                "/api/pixel",
                "/api/exposure",
                "/api/files",
                "/api/plot",
                "/api/cancel",
                "/x"
            ])
            .prop_map(str::to_string),
            "/[ -~]{0,20}",
        ];
        let token =
            prop_oneof![3 => Just(format!("token={TOKEN}&")), 1 => Just(String::new()), 1 => Just("token=00&".into())];
        let file = prop_oneof![Just("file=0&".to_string()), Just(String::new()), "file=[0-9a-z./]{0,4}&"];
        let name = prop_oneof![Just(""), Just("name=curves_dark&"), Just("name=curves_light&"), Just("name=x&")];
        let pairs = prop::collection::vec((key(), value()), 0..6);
        (path, token, file, name, pairs).prop_map(|(path, token, file, name, pairs)| {
            let mut q = form_urlencoded::Serializer::new(String::new());
            for (k, v) in &pairs {
                // Charts are computed by experiments that take seconds: the property test keeps to the quick ones.
                if k != "name" {
                    q.append_pair(k, v);
                }
            }
            format!("{path}?{token}{file}{name}{}", q.finish())
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

        #[test]
        fn any_request_is_answered_2xx_or_4xx_without_panic(
            target in target(),
            method in prop::sample::select(vec!["GET", "HEAD", "POST", "DELETE"]),
            host in prop_oneof![Just(format!("127.0.0.1:{PORT}")), Just(format!("LOCALHOST:{PORT}")), "[ -~]{0,20}"],
            origin in prop::option::of(prop_oneof![Just(format!("http://127.0.0.1:{PORT}")), "[ -~]{0,20}"]),
        ) {
            let mut headers = vec![("host".to_string(), host)];
            if let Some(o) = origin {
                headers.push(("origin".to_string(), o));
            }
            let head = Head { method: method.to_string(), target, headers };
            let r = app().respond(&head);
            prop_assert!((200..300).contains(&r.status) || (400..500).contains(&r.status),
                "{head:?}: {} {}", r.status, String::from_utf8_lossy(&r.body));
            if r.status >= 400 {
                prop_assert!(r.body.len() > 1, "an error says why");
            }
        }

        #[test]
        fn any_options_of_a_render_or_probe_are_answered_2xx_or_4xx_without_panic(
            path in prop::sample::select(vec!["/api/render", "/api/pixel", "/api/exposure"]),
            pairs in prop::collection::vec((key(), value()), 0..5),
            x in 0usize..10,
            y in 0usize..8,
        ) {
            let mut q = form_urlencoded::Serializer::new(String::new());
            q.append_pair("token", TOKEN).append_pair("file", "0");
            if path == "/api/pixel" {
                q.append_pair("x", &x.to_string()).append_pair("y", &y.to_string());
            }
            for (k, v) in pairs.iter().filter(|(k, _)| !RESERVED.contains(&k.as_str())) {
                q.append_pair(k, v);
            }
            let target = format!("{path}?{}", q.finish());
            let r = get(&target);
            prop_assert!((200..300).contains(&r.status) || (400..500).contains(&r.status),
                "{target}: {} {}", r.status, String::from_utf8_lossy(&r.body));
            if r.status == 200 && path != "/api/pixel" {
                prop_assert!(r.body.starts_with(b"\x89PNG"));
            }
        }
    }
}
