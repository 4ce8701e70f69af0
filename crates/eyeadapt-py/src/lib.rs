//! `eyeadapt` for Python: numpy in and out, over the same crates as the command line. Nothing of the model is
//! here: options are the CLI's own argument types (`eyeadapt_cli::args`), files are read by `eyeadapt-io` and
//! calibrated as `eyeadapt map` does (`eyeadapt_cli::read`), pixels go through `eyeadapt-model`, and the file
//! commands (`map_file`, `sequence` in the Python layer) run the CLI's code in-process, so their bytes are the CLI's.
//! Every call releases the GIL while it computes; `threads` runs it on a pool of that size.
//!
//! The Python package (`python/eyeadapt`) wraps this module (`eyeadapt._eyeadapt`) with the documented signatures.

mod arrays;
mod errors;

use arrays::{frame_from, frame_to_numpy, owned, plane_to_numpy, scene_from};
use clap::{Parser, ValueEnum};
use eyeadapt_cli::args::{CropArg, DeviceArg, InputArgs, ModelArgs, SelectArgs, TimeCourseArg};
use eyeadapt_cli::device_choice::{Devices, Mapper};
use eyeadapt_model::adapter::PreAdaptation;
use eyeadapt_model::display::DEFAULT_ADAPTATION;
use eyeadapt_model::temporal::TimeCourse;
use eyeadapt_model::{Frame, StaticOperator};
use numpy::{PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

/// A value of one of the CLI's option enums by its name (`"fast"`, `"shoulder"`), or a `ValueError` listing them.
fn choice<T: ValueEnum>(option: &str, name: &str) -> PyResult<T> {
    T::from_str(name, false).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value())
            .map(|p| p.get_name().to_string())
            .collect();
        PyValueError::new_err(format!("{option} must be one of {}, not '{name}'", names.join(", ")))
    })
}

/// The thread pool for `threads` threads: the process's global pool when it has that size (the first call with
/// `threads` sizes it, as `--threads` does for the CLI, so that threads the commands spawn themselves, such as
/// `sequence`'s reader and writer, keep to it too), else a pool of that size, built once and kept.
fn pool(n: usize) -> PyResult<Option<Arc<rayon::ThreadPool>>> {
    static POOLS: Mutex<BTreeMap<usize, Arc<rayon::ThreadPool>>> = Mutex::new(BTreeMap::new());
    let _ = rayon::ThreadPoolBuilder::new().num_threads(n).build_global();
    if rayon::current_num_threads() == n {
        return Ok(None);
    }
    let mut pools = POOLS.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(p) = pools.get(&n) {
        return Ok(Some(p.clone()));
    }
    let built = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(Some(pools.entry(n).or_insert(Arc::new(built)).clone()))
}

/// Run `f` without the GIL, on `threads` threads if given ([`pool`]; else on the global pool: all cores).
fn compute<T: Send>(py: Python<'_>, threads: Option<usize>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    let pool = match threads {
        None => None,
        Some(0) => return Err(PyValueError::new_err("threads must be at least 1")),
        Some(n) => pool(n)?,
    };
    Ok(py.detach(|| match pool {
        Some(pool) => pool.install(f),
        None => f(),
    }))
}

/// The model's options of the CLI (`ModelArgs`), alone on a command line.
#[derive(Parser)]
struct ModelLine {
    #[command(flatten)]
    model: ModelArgs,
}

/// The model's options from Python keyword arguments, parsed by the CLI's own definitions, so that names, defaults
/// and checks are `eyeadapt map`'s: `sigma_s=0.03` is `--sigma-s 0.03`, `filter="exact"` is `--filter exact`. An
/// unknown name or a bad value is a `ValueError`; the operator is validated by the model.
fn model_args(options: Option<&Bound<'_, PyDict>>) -> PyResult<ModelArgs> {
    let mut argv = vec!["eyeadapt".to_string()];
    for (key, value) in options.into_iter().flatten() {
        let key: String = key.extract()?;
        if value.is_none() {
            continue;
        }
        let flag = format!("--{}", key.replace('_', "-"));
        // A bool is a switch (`acuity=True` is `--acuity`), not a number.
        if value.is_instance_of::<pyo3::types::PyBool>() {
            if value.is_truthy()? {
                argv.push(flag);
            }
            continue;
        }
        argv.push(flag);
        // Numbers as the f32 the model holds, written so that they parse back to exactly it.
        argv.push(match value.extract::<f32>() {
            Ok(number) if !value.is_instance_of::<pyo3::types::PyString>() => number.to_string(),
            _ => value.str()?.to_string(),
        });
    }
    let args = ModelLine::try_parse_from(argv).map_err(usage)?.model;
    args.operator().validate().map_err(errors::model)?;
    Ok(args)
}

/// [`model_args`] for `what`, which runs on the CPU: `device='gpu'` is refused, not silently ignored.
fn cpu_model_args(options: Option<&Bound<'_, PyDict>>, what: &str) -> PyResult<ModelArgs> {
    let args = model_args(options)?;
    if matches!(args.device, DeviceArg::Gpu) {
        return Err(PyValueError::new_err(format!(
            "device='gpu': {what} runs on the CPU (tonemap, map_file, sequence and command take a GPU)"
        )));
    }
    Ok(args)
}

/// The model's options for a display alone: [`model_args`] of the display's peak and highlights, for `hdr` if given.
fn display_args(
    py: Python<'_>,
    hdr: Option<&str>,
    peak: Option<f32>,
    highlights: Option<&str>,
    knee: Option<f32>,
) -> PyResult<ModelArgs> {
    let options = PyDict::new(py);
    options.set_item("hdr", hdr)?;
    options.set_item("display_peak", peak)?;
    options.set_item("highlights", highlights)?;
    options.set_item("knee", knee)?;
    model_args(Some(&options))
}

/// The model options' defaults, the CLI's (`eyeadapt map --help`), for the Python layer's signatures.
fn model_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let name = |v: Option<clap::builder::PossibleValue>| v.map(|p| p.get_name().to_string());
    // As the shortest decimal that is the f32 (0.02, not 0.019999999552965164): it parses back to the same f32.
    let number = |v: f32| v.to_string().parse::<f64>().unwrap_or(f64::from(v));
    let m = ModelLine::try_parse_from(["eyeadapt"]).map_err(usage)?.model;
    let d = PyDict::new(py);
    d.set_item("sigma_s", number(m.sigma_s))?;
    d.set_item("sigma_g", number(m.sigma_g))?;
    // The SDR display's (`hdr=None`): with `hdr`, the model's HDR display has its own, as in the CLI.
    let display = m.operator().display;
    d.set_item("display_adaptation", number(display.adaptation))?;
    d.set_item("display_peak", number(display.peak))?;
    d.set_item("highlights", name(m.highlights.to_possible_value()))?;
    d.set_item("knee", number(m.knee))?;
    d.set_item("display", name(m.display.to_possible_value()))?;
    d.set_item("filter", name(m.filter.to_possible_value()))?;
    d.set_item("fov", number(m.fov))?;
    d.set_item("acuity", m.acuity)?;
    d.set_item("glare", m.glare)?;
    d.set_item("glare_age", number(m.glare_age))?;
    d.set_item("glare_pigment", number(m.glare_pigment))?;
    d.set_item("blue_shift", m.blue_shift)?;
    d.set_item("human", m.human)?;
    Ok(d)
}

/// A command-line error of clap as a `ValueError`, without clap's `error: ` prefix.
fn usage(e: clap::Error) -> PyErr {
    let text = e.render().to_string();
    PyValueError::new_err(text.strip_prefix("error: ").unwrap_or(&text).trim_end().to_string())
}

/// A file read by [`read`].
#[pyclass(frozen, module = "eyeadapt")]
struct Image {
    /// H×W×3 float32, linear Rec. 709 RGB in file units.
    #[pyo3(get)]
    rgb: Py<PyAny>,
    /// cd/m² per file unit, resolved as `eyeadapt map` resolves it.
    #[pyo3(get)]
    scale: f32,
    /// Where the scale came from, in words.
    #[pyo3(get)]
    calibration: String,
    path: PathBuf,
    input: InputArgs,
    info: OnceLock<Py<PyAny>>,
}

#[pymethods]
impl Image {
    /// What `eyeadapt info --json` says of the file, read the same way (a dict; computed on first use).
    #[getter]
    fn info(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        if let Some(info) = self.info.get() {
            return Ok(info.clone_ref(py));
        }
        let (path, input) = (&self.path, &self.input);
        let json = py.detach(|| eyeadapt_cli::info_json(path, input)).map_err(errors::to_py)?;
        let dict = py.import("json")?.call_method1("loads", (json,))?.unbind();
        Ok(self.info.get_or_init(|| dict).clone_ref(py))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let shape = self.rgb.bind(py).getattr("shape")?.repr()?;
        Ok(format!("<eyeadapt.Image {} {shape}, {} cd/m² per unit>", self.path.display(), self.scale))
    }
}

/// Read an HDR file: see `eyeadapt.read`.
#[pyfunction]
#[pyo3(signature = (path, *, part=None, view=None, layer=None, crop=None, scale=None, scene_luminance=None, max_pixels=eyeadapt_io::DEFAULT_MAX_SAMPLES))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of the Python function
fn read(
    py: Python<'_>,
    path: PathBuf,
    part: Option<String>,
    view: Option<String>,
    layer: Option<String>,
    crop: Option<&str>,
    scale: Option<f32>,
    scene_luminance: Option<f32>,
    max_pixels: u64,
) -> PyResult<Image> {
    if scale.is_some() && scene_luminance.is_some() {
        return Err(PyValueError::new_err("give scale or scene_luminance, not both"));
    }
    let crop = crop.map(|c| choice::<CropArg>("crop", c)).transpose()?;
    let select = SelectArgs { part, view, layer, crop, max_pixels };
    let input = InputArgs { inputs: vec![path.clone()], scale, scene_luminance, select };
    input.checked_calibration().map_err(|e| PyValueError::new_err(e.to_string()))?;
    let (image, calibration) = py.detach(|| eyeadapt_cli::read(&path, &input)).map_err(errors::to_py)?;
    Ok(Image {
        rgb: frame_to_numpy(py, image.frame).unbind(),
        scale: calibration.scale,
        calibration: calibration.source.to_string(),
        path,
        input,
        info: OnceLock::new(),
    })
}

/// The adaptation maps of a mapped frame: cones' and rods' `I_A` (cd/m², Eq. 8-10) and the mesopic factor (Eq. 11).
fn adaptation_dict<'py>(py: Python<'py>, a: &eyeadapt_model::local::AdaptationMaps) -> PyResult<Bound<'py, PyDict>> {
    let mesopic: Vec<f32> = a.cone.values().iter().map(|&v| eyeadapt_model::mesopic::mesopic_factor(v)).collect();
    let d = PyDict::new(py);
    d.set_item("cone", plane_to_numpy(py, &a.cone))?;
    d.set_item("rod", plane_to_numpy(py, &a.rod))?;
    d.set_item("mesopic", owned(py, mesopic, (a.cone.width(), a.cone.height(), 1)))?;
    Ok(d)
}

/// Tone map a scene in cd/m²: see `eyeadapt.tonemap`.
#[pyfunction]
#[pyo3(signature = (rgb, *, threads=None, return_adaptation=false, **model))]
fn tonemap<'py>(
    py: Python<'py>,
    rgb: PyReadonlyArray3<'py, f32>,
    threads: Option<usize>,
    return_adaptation: bool,
    model: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let model = model_args(model)?;
    let scene = scene_from(&rgb)?;
    drop(rgb);
    let (op, filter) = (model.operator(), model.filter());
    // On the device `map --device` would take; the maps come from the CPU path only.
    let maps = "return_adaptation=True returns the adaptation maps, which the GPU path does not read back";
    let devices = Devices::new(model.device, &op, model.filter, return_adaptation.then_some(maps), 0)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let mut mapper = Mapper::new(devices);
    let (display, adaptation, _) = compute(py, threads, || mapper.map(&op, filter, scene))?.map_err(errors::to_py)?;
    let adaptation = match (return_adaptation, adaptation) {
        (true, Some(maps)) => Some(adaptation_dict(py, &maps)?),
        _ => None,
    };
    let display = frame_to_numpy(py, display);
    match adaptation {
        Some(a) => Ok((display, a).into_pyobject(py)?.into_any()),
        None => Ok(display),
    }
}

/// Display luminance to sRGB codes: see `eyeadapt.to_sdr`.
#[pyfunction]
#[pyo3(signature = (display, *, peak=None, highlights=None, knee=None, depth=8, threads=None))]
fn to_sdr<'py>(
    py: Python<'py>,
    display: PyReadonlyArray3<'py, f32>,
    peak: Option<f32>,
    highlights: Option<&str>,
    knee: Option<f32>,
    depth: u32,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let screen = display_args(py, None, peak, highlights, knee)?.operator().display;
    let frame = frame_from(&display)?;
    drop(display);
    let size = (frame.width(), frame.height(), 3);
    match depth {
        8 => Ok(owned(py, compute(py, threads, || eyeadapt_io::sdr::quantize8(&screen.frame_to_sdr(frame)))?, size)),
        16 => Ok(owned(py, compute(py, threads, || eyeadapt_io::sdr::quantize16(&screen.frame_to_sdr(frame)))?, size)),
        other => Err(PyValueError::new_err(format!("depth must be 8 or 16, not {other}"))),
    }
}

/// Display luminance to PQ or HLG codes: see `eyeadapt.to_hdr`.
#[pyfunction]
#[pyo3(signature = (display, *, transfer="pq", peak=None, highlights=None, knee=None, threads=None))]
fn to_hdr<'py>(
    py: Python<'py>,
    display: PyReadonlyArray3<'py, f32>,
    transfer: &str,
    peak: Option<f32>,
    highlights: Option<&str>,
    knee: Option<f32>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let (screen, transfer) = display_args(py, Some(transfer), peak, highlights, knee)?.hdr().expect("hdr was given");
    let frame = frame_from(&display)?;
    drop(display);
    let size = (frame.width(), frame.height(), 3);
    let codes = compute(py, threads, || {
        let mut light = frame.into_pixels();
        eyeadapt_io::hdr_png::to_display_light(&mut light, &screen);
        eyeadapt_io::hdr_png::signal16(&light, transfer)
    })?;
    Ok(owned(py, codes, size))
}

/// Run one command line of the CLI in-process (without the program's name); returns the files that failed
/// (`map`, `info`) or the command's summary (`sequence`, `simulate`, `validate`).
#[pyfunction]
#[pyo3(signature = (argv, *, threads=None))]
fn run_cli(py: Python<'_>, argv: Vec<String>, threads: Option<usize>) -> PyResult<Py<PyAny>> {
    let cli = eyeadapt_cli::Cli::try_parse_from(std::iter::once("eyeadapt".to_string()).chain(argv)).map_err(usage)?;
    match compute(py, threads, || eyeadapt_cli::execute(&cli))?.map_err(errors::to_py)? {
        eyeadapt_cli::Done::Files { failed } => Ok(failed.into_pyobject(py)?.into_any().unbind()),
        eyeadapt_cli::Done::Summary(s) => Ok(s.into_pyobject(py)?.into_any().unbind()),
    }
}

/// What the eye saw before: a luminance in cd/m² (a number) or a scene in cd/m² (an H×W×3 array, brought into the
/// model's range as every scene is, [`scene_from`]).
enum Before {
    Luminance(f32),
    Scene(Frame),
}

impl Before {
    fn from_py(value: &Bound<'_, PyAny>) -> PyResult<Self> {
        if value.is_instance_of::<PyFloat>() || value.is_instance_of::<PyInt>() {
            return Ok(Before::Luminance(value.extract()?));
        }
        let array: PyReadonlyArray3<'_, f32> = value.extract().map_err(|_| {
            PyValueError::new_err("what the eye saw before is a luminance in cd/m² or an H×W×3 float32 array")
        })?;
        Ok(Before::Scene(scene_from(&array)?))
    }

    fn pre_adaptation(&self) -> PreAdaptation<'_> {
        match self {
            Before::Luminance(l) => PreAdaptation::Luminance(*l),
            Before::Scene(frame) => PreAdaptation::Scene(frame),
        }
    }
}

/// The time-dependent model: see `eyeadapt.Adapter`.
#[pyclass(module = "eyeadapt", name = "Adapter", subclass)]
struct PyAdapter {
    inner: eyeadapt_model::Adapter<'static>,
    width: usize,
    height: usize,
    threads: Option<usize>,
}

impl PyAdapter {
    fn check_size(&self, frame: &Frame) -> PyResult<()> {
        if (frame.width(), frame.height()) == (self.width, self.height) {
            return Ok(());
        }
        Err(PyValueError::new_err(format!(
            "the adapter is {}x{} (width x height); this frame is {}x{}",
            self.width,
            self.height,
            frame.width(),
            frame.height()
        )))
    }
}

#[pymethods]
impl PyAdapter {
    #[new]
    #[pyo3(signature = (width, height, *, time_course="paper", start_adapted_to=None, pre_adaptation_time=300.0, threads=None, **model))]
    #[allow(clippy::too_many_arguments)] // the keyword arguments of the Python class
    fn new(
        py: Python<'_>,
        width: usize,
        height: usize,
        time_course: &str,
        start_adapted_to: Option<Bound<'_, PyAny>>,
        pre_adaptation_time: f64,
        threads: Option<usize>,
        model: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let course = choice::<TimeCourseArg>("time_course", time_course)?.course();
        let model = cpu_model_args(model, "the time course (Adapter, simulate)")?;
        let inner = eyeadapt_model::Adapter::new(model.operator(), model.filter(), course).map_err(errors::model)?;
        let mut adapter = PyAdapter { inner, width, height, threads };
        if let Some(before) = start_adapted_to {
            adapter.pre_adapt(py, &before, pre_adaptation_time, 0.0)?;
        }
        Ok(adapter)
    }

    /// Adapt to `before` (cd/m², or an H×W×3 scene in cd/m²) for `duration` seconds ending at `t0`, when the light
    /// changes: the next frame, at `t >= t0`, shows the eye `t - t0` seconds after the change (Eq. 14-17).
    #[pyo3(signature = (before, duration, t0=0.0))]
    fn pre_adapt(&mut self, py: Python<'_>, before: &Bound<'_, PyAny>, duration: f64, t0: f64) -> PyResult<()> {
        let before = Before::from_py(before)?;
        if let Before::Scene(frame) = &before {
            self.check_size(frame)?;
        }
        let inner = &mut self.inner;
        compute(py, self.threads, || inner.pre_adapt(before.pre_adaptation(), duration, t0))?.map_err(errors::model)
    }

    /// The frame `rgb` (H×W×3, cd/m²) seen at time `t` seconds: display luminance, H×W×3 float32 cd/m².
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        rgb: PyReadonlyArray3<'py, f32>,
        t: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let scene = scene_from(&rgb)?;
        drop(rgb);
        self.check_size(&scene)?;
        let inner = &mut self.inner;
        let mapped = compute(py, self.threads, || inner.process_owned(scene, t))?.map_err(errors::model)?;
        Ok(frame_to_numpy(py, mapped.display))
    }

    /// Bytes of the per-pixel adaptation state (Eq. 14-17).
    #[getter]
    fn state_bytes(&self) -> usize {
        self.inner.state_bytes()
    }

    /// Width of the frames, pixels.
    #[getter]
    fn width(&self) -> usize {
        self.width
    }

    /// Height of the frames, pixels.
    #[getter]
    fn height(&self) -> usize {
        self.height
    }
}

/// The scene at times after a change of light: see `eyeadapt.simulate`.
#[pyfunction]
#[pyo3(signature = (scene, before, *, at, before_duration=300.0, time_course="paper", threads=None, **model))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of the Python function
fn simulate<'py>(
    py: Python<'py>,
    scene: PyReadonlyArray3<'py, f32>,
    before: &Bound<'py, PyAny>,
    at: Vec<f64>,
    before_duration: f64,
    time_course: &str,
    threads: Option<usize>,
    model: Option<&Bound<'py, PyDict>>,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    if let Some(t) = at.iter().find(|t| !(t.is_finite() && **t >= 0.0)) {
        return Err(PyValueError::new_err(format!("times after the change must be >= 0 s, not {t}")));
    }
    let (w, h) = (scene.shape()[1], scene.shape()[0]);
    let mut adapter = PyAdapter::new(py, w, h, time_course, None, 0.0, threads, model)?;
    adapter.pre_adapt(py, before, before_duration, 0.0)?;
    let frame = scene_from(&scene)?;
    drop(scene);
    // In time order, as the eye lives them; returned in the order asked for.
    let mut order: Vec<usize> = (0..at.len()).collect();
    order.sort_by(|&a, &b| at[a].total_cmp(&at[b]));
    let inner = &mut adapter.inner;
    let frames = compute(py, threads, || {
        let mut out: Vec<Option<Frame>> = vec![None; at.len()];
        for &i in &order {
            out[i] = Some(inner.process(&frame, at[i])?.display);
        }
        Ok::<_, eyeadapt_model::ModelError>(out)
    })?
    .map_err(errors::model)?;
    Ok(frames.into_iter().map(|f| frame_to_numpy(py, f.expect("every time processed"))).collect())
}

/// The dark-adaptation threshold experiment: see `eyeadapt.validate_tvi`.
#[pyfunction]
#[pyo3(signature = (*, display_adaptation=DEFAULT_ADAPTATION, threads=None))]
fn validate_tvi<'py>(py: Python<'py>, display_adaptation: f32, threads: Option<usize>) -> PyResult<Bound<'py, PyDict>> {
    use eyeadapt_model::validation::{self, Tvi};
    let mut op = StaticOperator::default();
    op.display.adaptation = display_adaptation;
    op.validate().map_err(errors::model)?;
    let setup = Tvi::standard(&op);
    let times = setup.times();
    let courses = [("paper", TimeCourse::Paper), ("fitted", TimeCourse::Fitted)];
    let runs = compute(py, threads, || {
        courses
            .iter()
            .map(|(_, course)| validation::run(&setup, &op, &eyeadapt_model::filter::Exact, *course))
            .collect::<Result<Vec<_>, _>>()
    })?
    .map_err(errors::model)?;
    let out = PyDict::new(py);
    out.set_item("background_cd_m2", setup.background)?;
    out.set_item("white_cd_m2", setup.white)?;
    out.set_item("white_duration_s", setup.white_duration)?;
    out.set_item("jnd_cd_m2", setup.jnd)?;
    out.set_item("times_s", numpy::PyArray1::from_slice(py, &times))?;
    for ((name, _), detections) in courses.iter().zip(&runs) {
        let d = PyDict::new(py);
        let targets: Vec<f32> = detections.iter().map(|x| x.target).collect();
        let seen: Vec<f64> = detections.iter().map(|x| x.seen.unwrap_or(f64::NAN)).collect();
        // The threshold above the background, as dark adaptometry reports it and `validate tvi` fits it.
        let curve = validation::increment_curve(detections, &times, setup.background);
        let increments: Vec<f64> = curve.iter().map(|(_, v)| v.unwrap_or(f64::NAN)).collect();
        d.set_item("target_cd_m2", numpy::PyArray1::from_vec(py, targets))?;
        d.set_item("seen_s", numpy::PyArray1::from_vec(py, seen))?;
        d.set_item("increment_log10_cd_m2", numpy::PyArray1::from_vec(py, increments))?;
        if let Some(p) = validation::fit_dark(&curve) {
            let phases = PyDict::new(py);
            phases.set_item("cone_tau_s", p.cone_tau_s)?;
            phases.set_item("cone_plateau_log10", p.cone_plateau)?;
            phases.set_item("break_s", p.break_s)?;
            phases.set_item("s2_log10_per_min", p.s2)?;
            phases.set_item("knee_s", p.knee_s)?;
            phases.set_item("s3_log10_per_min", p.s3)?;
            phases.set_item("final_threshold_log10", p.final_threshold)?;
            phases.set_item("final_s", p.final_s)?;
            phases.set_item("rms_log10", p.rms)?;
            d.set_item("phases", phases)?;
        }
        out.set_item(*name, d)?;
    }
    Ok(out)
}

/// The native module, `eyeadapt._eyeadapt`.
#[pymodule]
fn _eyeadapt(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Image>()?;
    m.add_class::<PyAdapter>()?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(tonemap, m)?)?;
    m.add_function(wrap_pyfunction!(to_sdr, m)?)?;
    m.add_function(wrap_pyfunction!(to_hdr, m)?)?;
    m.add_function(wrap_pyfunction!(run_cli, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(validate_tvi, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MODEL_DEFAULTS", model_defaults(m.py())?)?;
    Ok(())
}
