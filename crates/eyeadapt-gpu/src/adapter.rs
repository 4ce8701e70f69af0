//! The time-dependent operator on the GPU: [`eyeadapt_model::Adapter`] executed by the passes of
//! `shaders/temporal.wgsl`, its per-pixel state (both systems' courses, 32 bytes a pixel, as on the CPU) kept in
//! device buffers across frames. Host memory stays that of the frame in and the frame out.

use crate::device::{Gpu, GpuError, Pass};
use crate::engine::{Engine, Params};
use crate::operator::{read_back, OutputBuffers, Picture, Readback};
use eyeadapt_model::adapter::PreAdaptation;
use eyeadapt_model::temporal::TimeCourse;
use eyeadapt_model::{colour, Frame, ModelError, StaticOperator};
use wgpu::BufferUsages as U;

/// The state on the device: `(sigma_in, sigma_fin, start, energy)` of cones and of rods, a `vec4<f32>` each per
/// pixel.
struct State {
    width: usize,
    height: usize,
    cone: wgpu::Buffer,
    rod: wgpu::Buffer,
}

impl State {
    fn new(gpu: &Gpu, width: usize, height: usize) -> Result<Self, GpuError> {
        let bytes = 16 * (width * height) as u64;
        let buffer = |what| gpu.storage(what, bytes, U::STORAGE);
        Ok(Self {
            width,
            height,
            cone: buffer("the cones' adaptation state")?,
            rod: buffer("the rods' adaptation state")?,
        })
    }
}

/// A time as the shaders take it: the nearest f32 and the rest of the f64.
fn split(t: f64) -> (f32, f32) {
    let head = t as f32;
    (head, (t - f64::from(head)) as f32)
}

/// A frame whose passes were submitted and whose output has not been read yet.
#[derive(Clone, Copy)]
struct InFlight {
    slot: usize,
    kind: Readback,
    width: usize,
    height: usize,
}

/// The time-dependent operator of Ledda et al. 2004, section 5.2, on the GPU: the API of
/// [`eyeadapt_model::Adapter`] (frames with their times in, display frames out), the same courses, the state on the
/// device.
///
/// [`GpuAdapter::process`] runs one frame and waits for it. [`GpuAdapter::submit`] overlaps frames: it returns the
/// frame submitted before, read while this one's passes run, so that the host's work between two calls (decoding
/// the next frame, encoding the last) runs while the device works; [`GpuAdapter::finish`] takes the last.
pub struct GpuAdapter {
    engine: Engine,
    course: TimeCourse,
    state: Option<State>,
    pending: Option<([f32; 2], f64)>,
    change: Option<f64>,
    /// Two output buffers of each kind, used in turn, so that a frame's output is written while the last is read.
    display: [Option<OutputBuffers>; 2],
    sdr8: [Option<OutputBuffers>; 2],
    next_slot: usize,
    in_flight: Option<InFlight>,
}

impl GpuAdapter {
    /// An adapter with no history: the first frame is seen fully adapted.
    pub fn new(gpu: Gpu, op: StaticOperator, course: TimeCourse) -> Result<Self, GpuError> {
        Ok(Self {
            engine: Engine::new(gpu, op)?,
            course,
            state: None,
            pending: None,
            change: None,
            display: [None, None],
            sdr8: [None, None],
            next_slot: 0,
            in_flight: None,
        })
    }

    /// The GPU it runs on.
    pub fn gpu(&self) -> &Gpu {
        &self.engine.gpu
    }

    fn params(&self, w: usize, h: usize, t: f64, change: f64) -> Params {
        let ((t, t_rest), (change, change_rest)) = (split(t), split(change));
        Params {
            course: u32::from(self.course == TimeCourse::Fitted),
            t,
            t_rest,
            change,
            change_rest,
            ..self.engine.params(w, h)
        }
    }

    /// As [`eyeadapt_model::Adapter::pre_adapt`]: adapt to `before` for `duration` seconds ending at time `t0`,
    /// when the light changes.
    pub fn pre_adapt(&mut self, before: PreAdaptation<'_>, duration: f64, t0: f64) -> Result<(), GpuError> {
        if !(duration.is_finite() && duration >= 0.0) {
            let why = "must be >= 0 s";
            return Err(
                ModelError::InvalidParameter { name: "pre-adaptation time", value: duration as f32, why }.into()
            );
        }
        if !t0.is_finite() {
            let why = "must be finite";
            return Err(ModelError::InvalidParameter { name: "time of the change", value: t0 as f32, why }.into());
        }
        self.refuse_in_flight("pre_adapt")?;
        self.change = Some(t0);
        let since = t0 - duration;
        match before {
            PreAdaptation::Scene(scene) => {
                let (w, h) = (scene.width(), scene.height());
                let params = Params { since: since as f32, ..self.params(w, h, t0, t0) };
                self.engine.upload(scene, &params)?;
                let mut enc = self.engine.adaptation()?;
                self.state = None;
                let state = State::new(&self.engine.gpu, w, h)?;
                let (params, _, ia_cone, ia_rod) = self.engine.buffers();
                let bindings = [(0, params), (12, ia_cone), (13, ia_rod), (16, &state.cone), (17, &state.rod)];
                self.engine.gpu.dispatch(&mut enc, Pass::Settle, &bindings, (w * h) as u32);
                self.engine.gpu.submit_and_wait(enc)?;
                self.state = Some(state);
                self.pending = None;
            }
            PreAdaptation::Luminance(l) => {
                if !(l.is_finite() && l > 0.0) {
                    let why = "must be > 0 cd/m²";
                    return Err(ModelError::InvalidParameter { name: "pre-adaptation luminance", value: l, why }.into());
                }
                let op = &self.engine.op;
                let sigma = [op.cone.half_saturation(l), op.rod.half_saturation(colour::scotopic([l; 3]))];
                self.state = None;
                self.pending = Some((sigma, since));
            }
        }
        Ok(())
    }

    /// Submit `scene` seen at time `t` (s), updating the state, with its output to be read back as `kind`; returns
    /// the frame submitted before, if any (read once this frame's luminance pass has run, so after the last frame's
    /// passes, while this one's run).
    pub fn submit(&mut self, scene: &Frame, t: f64, kind: Readback) -> Result<Option<Picture>, GpuError> {
        let (w, h) = (scene.width(), scene.height());
        if let Some(s) = &self.state {
            if (s.width, s.height) != (w, h) {
                // Checked before anything is taken: a rejected frame leaves the state as it was.
                let why = format!("frame size changed from {}x{} to {w}x{h}", s.width, s.height);
                return Err(ModelError::InvalidFrame(why).into());
            }
        }
        if !t.is_finite() {
            return Err(
                ModelError::InvalidParameter { name: "frame time", value: t as f32, why: "must be finite" }.into()
            );
        }
        let change = self.change.map_or(t, |c| c.min(t));
        let mut params = self.params(w, h, t, change);
        match (&self.state, self.pending) {
            (Some(_), _) => {}
            (None, Some((uniform, since))) => {
                (params.init, params.init_cone, params.init_rod, params.since) =
                    (2, uniform[0], uniform[1], since as f32);
            }
            (None, None) => (params.init, params.since) = (1, t as f32),
        }
        self.engine.upload(scene, &params)?;
        // Waits for this frame's luminance bounds, so for every pass of the frame before.
        let mut enc = self.engine.adaptation()?;
        let before = self.take_in_flight()?;
        if self.state.is_none() {
            self.state = Some(State::new(&self.engine.gpu, w, h)?);
        }
        let state = self.state.as_ref().expect("made above");
        let gpu = &self.engine.gpu;
        let slot = self.next_slot;
        let (out, what, pass, binding) = match kind {
            Readback::Display => (&mut self.display[slot], "the display frame", Pass::AdaptDisplay, 14),
            Readback::Sdr8 => (&mut self.sdr8[slot], "the SDR frame", Pass::AdaptSdr8, 15),
        };
        let out = OutputBuffers::ensure(out, gpu, what, w * h, kind.bytes_per_pixel())?;
        let (params, scene_buffer, ia_cone, ia_rod) = self.engine.buffers();
        let bindings = [
            (0, params),
            (2, scene_buffer),
            (12, ia_cone),
            (13, ia_rod),
            (binding, out.buffer()),
            (16, &state.cone),
            (17, &state.rod),
        ];
        gpu.dispatch(&mut enc, pass, &bindings, (w * h) as u32);
        out.copy(&mut enc, (w * h) as u64 * kind.bytes_per_pixel());
        gpu.queue.submit(Some(enc.finish()));
        gpu.check()?;
        self.in_flight = Some(InFlight { slot, kind, width: w, height: h });
        self.next_slot = 1 - slot;
        // The frame is taken: the change and the pending pre-adaptation are used up.
        self.change = None;
        self.pending = None;
        Ok(before)
    }

    /// The output of the last frame submitted, once its passes have run (`None` if none is in flight).
    pub fn finish(&mut self) -> Result<Option<Picture>, GpuError> {
        self.take_in_flight()
    }

    fn take_in_flight(&mut self) -> Result<Option<Picture>, GpuError> {
        let Some(f) = self.in_flight.take() else { return Ok(None) };
        let slots = match f.kind {
            Readback::Display => &self.display,
            Readback::Sdr8 => &self.sdr8,
        };
        let out = slots[f.slot].as_ref().expect("written by its frame");
        read_back(&self.engine.gpu, out, f.kind, f.width, f.height).map(Some)
    }

    fn refuse_in_flight(&self, what: &str) -> Result<(), GpuError> {
        match self.in_flight {
            Some(_) => {
                Err(GpuError::Unsupported(format!("{what} with a frame in flight: take it with finish() first")))
            }
            None => Ok(()),
        }
    }

    /// One frame, waited for: [`GpuAdapter::submit`] then [`GpuAdapter::finish`].
    fn process_as(&mut self, scene: &Frame, t: f64, kind: Readback) -> Result<Picture, GpuError> {
        self.refuse_in_flight("process")?;
        self.submit(scene, t, kind)?;
        Ok(self.finish()?.expect("the frame just submitted"))
    }

    /// The display frame (cd/m²) for `scene` (linear Rec. 709, cd/m²) seen at time `t` (s), updating the state, as
    /// [`eyeadapt_model::Adapter::process`].
    pub fn process(&mut self, scene: &Frame, t: f64) -> Result<Frame, GpuError> {
        match self.process_as(scene, t, Readback::Display)? {
            Picture::Display(f) => Ok(f),
            Picture::Sdr8(_) => unreachable!("a display read-back"),
        }
    }

    /// [`GpuAdapter::process`] to the 8-bit sRGB codes of the SDR display, RGB interleaved, encoded on the GPU.
    pub fn process_sdr8(&mut self, scene: &Frame, t: f64) -> Result<Vec<u8>, GpuError> {
        match self.process_as(scene, t, Readback::Sdr8)? {
            Picture::Sdr8(codes) => Ok(codes),
            Picture::Display(_) => unreachable!("an SDR read-back"),
        }
    }

    /// Bytes of adaptation state held on the device (one frame's worth, whatever the length of the sequence).
    pub fn state_bytes(&self) -> usize {
        self.state.as_ref().map_or(0, |s| 32 * s.width * s.height)
    }
}
