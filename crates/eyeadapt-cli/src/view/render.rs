//! The viewer's pictures, made by the commands' own code: a file read and calibrated as `map` does it
//! ([`scene::read`], [`scene::calibrated`]), mapped by the operator `map` runs ([`StaticOperator::map_owned`]) or, at
//! a time after a change of light, by `simulate`'s eye ([`simulate::adapter`]), and encoded as those commands write
//! a PNG ([`ImageKind::png`], [`ImageKind::encode`]). So a render is the file `eyeadapt map` (or `simulate` at
//! that time) writes for the same options, byte for byte.
//!
//! Renders run on a fixed number of slots with a bounded wait (beyond it: busy, 503). A render that carries a
//! page's ticket (its client id and a sequence number) is skipped when a newer one from that client has arrived
//! while it waited, and an exact filter's run stops within a row when one arrives while it runs (or the page says
//! it closed, [`Renderer::note`]): the page no longer wants it. The last few renders and files read are kept, so that the pixel
//! probe and a slider moved back cost no model run.

use super::options::Options;
use crate::args::{Before, FilterArg};
use crate::map::ImageKind;
use crate::{scene, simulate, validate};
use eyeadapt_io::HdrImage;
use eyeadapt_model::filter::{AdaptationFilter, Stoppable};
use eyeadapt_model::{calibration, colour, Plane};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Instant;

/// Model runs at once.
pub const SLOTS: usize = 2;
/// Renders waiting for a slot before more are refused as busy.
pub const MAX_WAITING: usize = 6;
/// Renders kept (each: the PNG and two adaptation maps, about 10 bytes a pixel, and the file read, shared).
const KEPT_RENDERS: usize = 6;
/// Files kept as read (12 bytes a pixel each).
const KEPT_IMAGES: usize = 2;
/// Pages (client ids) whose last sequence number is remembered.
const MAX_CLIENTS: usize = 256;
/// The display-relative value a plain exposure gives the scene's log-average: middle grey (the "key" 0.18 of
/// Reinhard et al. 2002, Photographic tone reproduction).
pub const EXPOSURE_KEY: f32 = 0.18;

/// A render, with what the pixel probe reads.
pub struct Rendered {
    /// The PNG.
    pub png: Vec<u8>,
    /// Size in pixels.
    pub width: usize,
    /// Size in pixels.
    pub height: usize,
    /// The file as read (file units), and the calibration scale that made it the scene.
    image: Arc<HdrImage>,
    scale: f32,
    /// Local adaptation luminance of the cones and of the rods (Eq. 8-10), cd/m².
    pub cone: Plane,
    /// As `cone`, for the rods.
    pub rod: Plane,
    /// Milliseconds the render took (reading a file not kept included).
    pub ms: f64,
}

impl Rendered {
    /// Photopic luminance of the scene at pixel `at` (row-major), cd/m²: the pixel of the calibrated scene the model
    /// saw ([`calibration::scene_value`], as [`scene::calibrated`] makes it).
    pub fn scene_luminance(&self, at: usize) -> f32 {
        let p = self.image.frame.pixels()[at];
        colour::photopic(p.map(|c| calibration::scene_value(c, self.scale)))
    }
}

/// Why a render gave no picture.
#[derive(Debug)]
pub enum Failure {
    /// The options or their values are wrong (400).
    Options(String),
    /// The file could not be read with these options (422).
    File(String),
    /// A newer render from the same page arrived while this one waited (204: nothing to show).
    Superseded,
    /// Every slot is taken and too many wait (503).
    Busy,
    /// Anything else (500).
    Internal(String),
}

impl Failure {
    fn of(e: anyhow::Error) -> Self {
        let text = format!("{e:#}");
        if crate::usage::is_usage(&e) || e.chain().any(|c| c.is::<eyeadapt_model::ModelError>()) {
            Failure::Options(text)
        } else if e.chain().any(|c| c.is::<eyeadapt_io::Error>()) {
            Failure::File(text)
        } else {
            Failure::Internal(text)
        }
    }
}

/// A page's claim on a render: its id and the render's sequence number.
pub struct Ticket<'a> {
    /// The page's id.
    pub client: &'a str,
    /// Increasing with every render the page asks for.
    pub seq: u64,
}

/// A few values kept, the most recently used first.
struct Kept<K, V> {
    entries: Vec<(K, Arc<V>)>,
    capacity: usize,
}

impl<K: PartialEq, V> Kept<K, V> {
    fn new(capacity: usize) -> Self {
        Self { entries: Vec::new(), capacity }
    }

    fn get(&mut self, key: &K) -> Option<Arc<V>> {
        let at = self.entries.iter().position(|(k, _)| k == key)?;
        let entry = self.entries.remove(at);
        let value = entry.1.clone();
        self.entries.insert(0, entry);
        Some(value)
    }

    fn put(&mut self, key: K, value: Arc<V>) {
        self.entries.retain(|(k, _)| *k != key);
        self.entries.insert(0, (key, value));
        self.entries.truncate(self.capacity);
    }
}

/// Counting the renders running and waiting.
#[derive(Default)]
struct Load {
    running: usize,
    waiting: usize,
}

/// A slot held; released when dropped.
struct Slot<'a>(&'a Renderer);

impl Drop for Slot<'_> {
    fn drop(&mut self) {
        let mut load = self.0.load.lock().unwrap_or_else(|p| p.into_inner());
        load.running -= 1;
        self.0.freed.notify_one();
    }
}

/// The files, the renders kept and the slots.
pub struct Renderer {
    files: Vec<PathBuf>,
    images: Mutex<Kept<(usize, String), HdrImage>>,
    renders: Mutex<Kept<(usize, String), Rendered>>,
    plots: Mutex<HashMap<(validate::Plot, u32), Arc<String>>>,
    latest: Mutex<HashMap<String, u64>>,
    load: Mutex<Load>,
    freed: Condvar,
}

/// `m`'s guard, also after a panic elsewhere while it was held (the data are caches and counters, still whole).
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Renderer {
    /// A renderer of `files` (the command line's, checked).
    pub fn new(files: Vec<PathBuf>) -> Self {
        Self {
            files,
            images: Mutex::new(Kept::new(KEPT_IMAGES)),
            renders: Mutex::new(Kept::new(KEPT_RENDERS)),
            plots: Mutex::new(HashMap::new()),
            latest: Mutex::new(HashMap::new()),
            load: Mutex::new(Load::default()),
            freed: Condvar::new(),
        }
    }

    /// A slot, after waiting for one; busy if too many wait already.
    fn slot(&self) -> Result<Slot<'_>, Failure> {
        let mut load = lock(&self.load);
        if load.running >= SLOTS && load.waiting >= MAX_WAITING {
            return Err(Failure::Busy);
        }
        load.waiting += 1;
        while load.running >= SLOTS {
            load = self.freed.wait(load).unwrap_or_else(|p| p.into_inner());
        }
        load.waiting -= 1;
        load.running += 1;
        Ok(Slot(self))
    }

    /// Note `ticket` as its page's latest (unless a newer one is known).
    pub fn note(&self, ticket: &Ticket<'_>) {
        let mut latest = lock(&self.latest);
        if latest.len() >= MAX_CLIENTS && !latest.contains_key(ticket.client) {
            latest.clear(); // pages come and go; forgetting old ones costs at most a render no one needed
        }
        let seq = latest.entry(ticket.client.to_string()).or_insert(ticket.seq);
        *seq = (*seq).max(ticket.seq);
    }

    fn superseded(&self, ticket: &Ticket<'_>) -> bool {
        lock(&self.latest).get(ticket.client).is_some_and(|&newest| newest > ticket.seq)
    }

    /// Keep `image` as file `index` read with `options`' reading options: a file read before the server started
    /// is not read again for the first render.
    pub fn keep_image(&self, index: usize, options: &Options, image: HdrImage) {
        let key = (index, format!("{:?}", options.input.read_options()));
        lock(&self.images).put(key, Arc::new(image));
    }

    /// File `index` as read with `options`' reading options (kept).
    fn image(&self, index: usize, options: &Options) -> anyhow::Result<Arc<HdrImage>> {
        let key = (index, format!("{:?}", options.input.read_options()));
        if let Some(image) = lock(&self.images).get(&key) {
            return Ok(image);
        }
        let image = Arc::new(eyeadapt_io::read(&self.files[index], &options.input.read_options())?);
        lock(&self.images).put(key, image.clone());
        Ok(image)
    }

    /// The render of file `index` with `options` (`key`: the options as text, the same for the same options); a
    /// render already kept is not made again.
    pub fn render(
        &self,
        index: usize,
        options: &Options,
        key: &str,
        ticket: Option<Ticket<'_>>,
    ) -> Result<Arc<Rendered>, Failure> {
        let key = (index, key.to_string());
        if let Some(r) = lock(&self.renders).get(&key) {
            return Ok(r);
        }
        if let Some(t) = &ticket {
            self.note(t);
        }
        let _slot = self.slot()?;
        if ticket.as_ref().is_some_and(|t| self.superseded(t)) {
            return Err(Failure::Superseded);
        }
        if let Some(r) = lock(&self.renders).get(&key) {
            return Ok(r); // made while this one waited
        }
        // An exact filter's run (minutes on a large picture) stops once the page wants another picture: the result
        // is then not the model's, and is neither kept nor sent.
        let stopped = AtomicBool::new(false);
        let unwanted = || {
            let gone = ticket.as_ref().is_some_and(|t| self.superseded(t));
            if gone {
                stopped.store(true, Ordering::Relaxed);
            }
            gone
        };
        let stoppable = Stoppable { stop: &unwanted };
        let filter: &dyn AdaptationFilter =
            if options.model.filter == FilterArg::Exact { &stoppable } else { options.model.filter() };
        let made = self.make(index, options, filter).map_err(Failure::of)?;
        if stopped.load(Ordering::Relaxed) {
            return Err(Failure::Superseded);
        }
        let rendered = Arc::new(made);
        lock(&self.renders).put(key, rendered.clone());
        Ok(rendered)
    }

    /// Read (or take the kept file), calibrate, map with `filter`, encode: `map`'s steps, or `simulate`'s at
    /// `options.t`.
    fn make(&self, index: usize, options: &Options, filter: &dyn AdaptationFilter) -> anyhow::Result<Rendered> {
        let t0 = Instant::now();
        let path = &self.files[index];
        options.input.checked_calibration()?;
        let op = options.model.operator();
        op.validate().map_err(|e| crate::usage::Usage(e.to_string()))?;
        let image = self.image(index, options)?;
        let calibration = scene::resolve(path, &image, &options.input)?;
        let scene = scene::calibrated((*image).clone(), calibration);
        let (width, height) = (scene.frame.width(), scene.frame.height());
        let mapped = match (options.t, options.before) {
            (Some(t), Some(before)) => {
                let course = options.time_course.course();
                let mut eye =
                    simulate::adapter(op, filter, course, &Before::Luminance(before), None, options.before_duration)?;
                eye.process(&scene.frame, t)?
            }
            _ => op.map_owned(scene.frame, filter)?,
        };
        let mut png = std::io::Cursor::new(Vec::new());
        ImageKind::png(options.model.hdr())
            .encode(&mut png, mapped.display, &op.display)
            .map_err(|kind| anyhow::anyhow!("encoding the picture: {kind}"))?;
        Ok(Rendered {
            png: png.into_inner(),
            width,
            height,
            image,
            scale: calibration.scale,
            cone: mapped.adaptation.cone,
            rod: mapped.adaptation.rod,
            ms: t0.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// A plain exposure of file `index` as a camera would show it: linear, its log-average at [`EXPOSURE_KEY`]
    /// times 2^`stops`, clipped, sRGB; an 8-bit PNG.
    pub fn exposure(&self, index: usize, options: &Options, stops: f32) -> Result<Vec<u8>, Failure> {
        let _slot = self.slot()?;
        let make = || -> anyhow::Result<Vec<u8>> {
            let image = self.image(index, options)?;
            let frame = &image.frame;
            let average = eyeadapt_model::calibration::log_average(frame).unwrap_or(1.0);
            let k = EXPOSURE_KEY * 2f32.powf(stops) / average;
            let pixels: Vec<[f32; 3]> = frame.pixels().iter().map(|p| p.map(|c| (c * k).clamp(0.0, 1.0))).collect();
            let mut png = std::io::Cursor::new(Vec::new());
            let (w, h) = (frame.width(), frame.height());
            eyeadapt_io::sdr::encode(&mut png, w, h, &pixels, eyeadapt_io::SdrFormat::Png8, |_| {})
                .map_err(|kind| anyhow::anyhow!("encoding the exposure: {kind}"))?;
            Ok(png.into_inner())
        };
        make().map_err(Failure::of)
    }

    /// The SVG of a `validate` chart at the display adaptation `l_da` (kept: the experiments take seconds).
    pub fn plot(&self, plot: validate::Plot, l_da: f32) -> Result<Arc<String>, Failure> {
        let key = (plot, l_da.to_bits());
        if let Some(svg) = lock(&self.plots).get(&key) {
            return Ok(svg.clone());
        }
        let _slot = self.slot()?;
        if let Some(svg) = lock(&self.plots).get(&key) {
            return Ok(svg.clone());
        }
        let svg = Arc::new(validate::svg(plot, l_da).map_err(Failure::of)?);
        let mut plots = lock(&self.plots);
        if plots.len() >= 64 {
            plots.clear();
        }
        plots.insert(key, svg.clone());
        Ok(svg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kept_values_drop_the_least_recently_used() {
        let mut k = Kept::new(2);
        k.put(1, Arc::new("a"));
        k.put(2, Arc::new("b"));
        assert_eq!(k.get(&1).as_deref(), Some(&"a"));
        k.put(3, Arc::new("c"));
        assert!(k.get(&2).is_none(), "2 was used least recently");
        assert_eq!((k.get(&1).as_deref(), k.get(&3).as_deref()), (Some(&"a"), Some(&"c")));
    }

    #[test]
    fn a_kept_image_is_not_read_again() {
        // The file does not exist: only the kept image can serve the request.
        let path = std::path::PathBuf::from("/nonexistent/eyeadapt-view-test.exr");
        let r = Renderer::new(vec![path.clone()]);
        let options = Options::defaults(&path);
        assert!(r.image(0, &options).is_err(), "not kept yet: read, and missing");
        // A 2x2 grey PFM, read as the server reads its files.
        let dir = tempfile::tempdir().unwrap();
        let pfm = dir.path().join("grey.pfm");
        let mut bytes = b"PF\n2 2\n-1.0\n".to_vec();
        bytes.extend(std::iter::repeat_n(1.0f32.to_le_bytes(), 12).flatten());
        std::fs::write(&pfm, bytes).unwrap();
        r.keep_image(0, &options, eyeadapt_io::read(&pfm, &options.input.read_options()).unwrap());
        assert_eq!(r.image(0, &options).unwrap().frame.width(), 2);
    }

    #[test]
    fn a_newer_ticket_supersedes_an_older_one_of_the_same_page_only() {
        let r = Renderer::new(Vec::new());
        r.note(&Ticket { client: "a", seq: 5 });
        r.note(&Ticket { client: "a", seq: 3 }); // a late arrival does not lower the mark
        r.note(&Ticket { client: "b", seq: 1 });
        assert!(r.superseded(&Ticket { client: "a", seq: 4 }));
        assert!(!r.superseded(&Ticket { client: "a", seq: 5 }));
        assert!(!r.superseded(&Ticket { client: "b", seq: 1 }));
    }

    #[test]
    fn an_exact_render_stops_within_a_row_when_its_page_asks_for_another() {
        // A 200x150 picture with the exact filter at sigma_s 40 px: about 11 s of CPU for the cones and rods (3 ns
        // a pair, 241² pairs a pixel); a newer ticket 0.3 s in stops it, and nothing is kept.
        let dir = tempfile::tempdir().unwrap();
        let pfm = dir.path().join("texture.pfm");
        let (w, h) = (200, 150);
        let mut bytes = format!("PF\n{w} {h}\n-1.0\n").into_bytes();
        for i in 0..w * h {
            let v = 1.0 + ((i * 7919) % 101) as f32;
            bytes.extend([v; 3].iter().flat_map(|c| c.to_le_bytes()));
        }
        std::fs::write(&pfm, bytes).unwrap();
        let r = Arc::new(Renderer::new(vec![pfm.clone()]));
        let options = || {
            let args = [pfm.to_str().unwrap(), "--filter", "exact", "--sigma-s-px", "40", "--device", "cpu"];
            <Options as clap::Parser>::try_parse_from(args).unwrap()
        };
        let started = Instant::now();
        let running = {
            let r = r.clone();
            let options = options();
            std::thread::spawn(move || r.render(0, &options, "exact", Some(Ticket { client: "a", seq: 1 })).err())
        };
        std::thread::sleep(std::time::Duration::from_millis(300));
        r.note(&Ticket { client: "a", seq: 2 });
        let failure = running.join().unwrap();
        assert!(matches!(failure, Some(Failure::Superseded)), "{failure:?}");
        assert!(started.elapsed().as_secs_f64() < 3.0, "stopped after {:?}", started.elapsed());
        assert!(lock(&r.renders).get(&(0, "exact".to_string())).is_none(), "a stopped render is not kept");
    }

    #[test]
    fn slots_are_bounded_and_busy_beyond_the_wait() {
        let r = Arc::new(Renderer::new(Vec::new()));
        let held: Vec<Slot<'_>> = (0..SLOTS).map(|_| r.slot().ok().unwrap()).collect();
        // Fill the wait from other threads, then one more is refused at once.
        let waiting: Vec<_> = (0..MAX_WAITING)
            .map(|_| {
                let r = r.clone();
                std::thread::spawn(move || r.slot().is_ok())
            })
            .collect();
        while lock(&r.load).waiting < MAX_WAITING {
            std::thread::yield_now();
        }
        assert!(matches!(r.slot(), Err(Failure::Busy)));
        drop(held);
        assert!(waiting.into_iter().all(|t| t.join().unwrap()), "the waiting ones get their turn");
        assert_eq!(lock(&r.load).running, 0);
    }
}
