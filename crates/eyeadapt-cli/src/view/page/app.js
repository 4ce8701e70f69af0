// eyeadapt view: the page. Every picture is rendered by the server with `eyeadapt map`'s code (or `simulate`'s
// at a time after a change of light); this script only says which options and shows the answers. Options are sent
// named as the command line's (scene_luminance for --scene-luminance) and only when they differ from its defaults,
// so that the picture is the file `eyeadapt map FILE -o OUT.png` with those options writes.
'use strict';

const token = new URLSearchParams(location.search).get('token') || '';
const client = Array.from(crypto.getRandomValues(new Uint8Array(12)), (b) => b.toString(16).padStart(2, '0')).join('');
const $ = (id) => document.getElementById(id);

// Defaults of the command line (eyeadapt map --help): the page sends an option only when it differs. Those of the
// human-vision fields are the server's, written into the page's fields as it serves it.
const DEFAULTS = {
  displayAdaptation: 40, highlights: 'shoulder', stage: 'adapted', filter: 'fast', timeCourse: 'paper',
  fov: Number($('fov').defaultValue), glareAge: Number($('glare-age').defaultValue),
  glarePigment: Number($('glare-pigment').defaultValue),
};
const HUMAN = { acuity: false, glare: false, blueShift: false, fov: DEFAULTS.fov, glareAge: DEFAULTS.glareAge,
  glarePigment: DEFAULTS.glarePigment };
// The number fields of the human-vision group and their state.
const NUMBERS = [['fov', 'fov'], ['glare-age', 'glareAge'], ['glare-pigment', 'glarePigment']];
const state = {
  file: 0,
  sceneLuminance: null, // null: the file's own calibration (no --scene-luminance)
  displayAdaptation: null, // null: the default
  highlights: DEFAULTS.highlights,
  stage: DEFAULTS.stage,
  filter: DEFAULTS.filter,
  time: false,
  t: 60,
  before: 1000,
  timeCourse: DEFAULTS.timeCourse,
  ...HUMAN, // acuity, glare, blue shift: off
  compare: 'model',
  stops: 0,
  split: 0.5,
};
let files = [];

// ---- numbers and words ----
function sig(v, digits = 3) {
  if (!isFinite(v)) return String(v);
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(digits - 1);
  return Number(v.toPrecision(digits)).toString();
}
function duration(s) {
  if (s < 60) return `${sig(s, 2)} s`;
  if (s < 3600) {
    const m = Math.floor(s / 60), r = Math.round(s - 60 * m);
    return r ? `${m} min ${r} s` : `${m} min`;
  }
  return `${sig(s / 3600, 2)} h`;
}
// "90", "1.5s", "2m", "1 min 30 s", "1h": seconds, or NaN.
function parseDuration(text) {
  const t = text.trim().replace(/\s+/g, '');
  const parts = t.match(/^(?:(\d+(?:\.\d*)?)h)?(?:(\d+(?:\.\d*)?)m(?:in)?)?(?:(\d+(?:\.\d*)?)s?)?$/);
  if (!parts || t === '') return NaN;
  return 3600 * (+parts[1] || 0) + 60 * (+parts[2] || 0) + (+parts[3] || 0);
}

// ---- the query ----
function options() {
  const q = new URLSearchParams();
  if (state.sceneLuminance !== null) q.set('scene_luminance', String(state.sceneLuminance));
  if (state.displayAdaptation !== null) q.set('display_adaptation', String(state.displayAdaptation));
  if (state.highlights !== DEFAULTS.highlights) q.set('highlights', state.highlights);
  if (state.stage !== DEFAULTS.stage) q.set('display', state.stage);
  if (state.filter !== DEFAULTS.filter) q.set('filter', state.filter);
  // The switches as `acuity=true` (`acuity` alone is the same); the field of view matters to acuity and glare only,
  // the eye's age and pigmentation to glare only (the command line refuses them without it).
  if (state.acuity) q.set('acuity', 'true');
  if (state.glare) q.set('glare', 'true');
  if (state.blueShift) q.set('blue_shift', 'true');
  if ((state.acuity || state.glare) && state.fov !== DEFAULTS.fov) q.set('fov', String(state.fov));
  if (state.glare && state.glareAge !== DEFAULTS.glareAge) q.set('glare_age', String(state.glareAge));
  if (state.glare && state.glarePigment !== DEFAULTS.glarePigment) q.set('glare_pigment', String(state.glarePigment));
  if (state.time) {
    q.set('t', String(state.t));
    q.set('before', String(state.before));
    if (state.timeCourse !== DEFAULTS.timeCourse) q.set('time_course', state.timeCourse);
  }
  return q;
}
function url(path, extra = {}) {
  const q = new URLSearchParams({ token, ...extra });
  return `${path}?${q}`;
}
function withOptions(path, extra) {
  const q = new URLSearchParams({ token, file: String(state.file), ...extra });
  for (const [k, v] of options()) q.append(k, v);
  return `${path}?${q}`;
}

// ---- renders: at most two in flight; a newer one waits in `pending`, replacing any older one waiting ----
let seq = 0;
let shown = 0; // the sequence number of the picture on screen
let inFlight = 0;
let pending = null;
let pictureUrl = null;
const view = $('view');

function requestRender() {
  seq += 1;
  view.dataset.state = 'loading';
  const job = { seq, file: state.file, href: withOptions('/api/render', { client, seq: String(seq) }) };
  if (inFlight >= 2) {
    pending = job;
    cancelBefore(seq); // the two in flight are not wanted: an exact render stops and frees its place
    return;
  }
  send(job);
}

// Tell the server that this page's renders before `upTo` are not wanted (a running exact filter stops within a row).
function cancelBefore(upTo) {
  const q = new URLSearchParams({ token, client, seq: String(upTo) });
  fetch(`/api/cancel?${q}`, { keepalive: true }).catch(() => {});
}

// A closed page wants nothing more.
addEventListener('pagehide', () => {
  seq += 1;
  cancelBefore(seq);
});

async function send(job) {
  inFlight += 1;
  try {
    const r = await fetch(job.href);
    if (r.status === 204) return; // the server skipped it: a newer one is on its way
    if (!r.ok) {
      const text = (await r.text()).trim();
      if (job.seq === seq) {
        $('message').textContent = `${r.status}: ${text}`;
        view.dataset.state = 'error';
      }
      return;
    }
    const blob = await r.blob();
    if (job.seq < shown) return; // a later picture is already on screen
    const timing = /dur=([\d.]+)/.exec(r.headers.get('Server-Timing') || '');
    await show(blob, job, timing ? Number(timing[1]) : null);
  } catch (e) {
    if (job.seq === seq) {
      $('message').textContent = `no answer from the viewer (${e.message}); is it still running?`;
      view.dataset.state = 'error';
    }
  } finally {
    inFlight -= 1;
    if (pending && inFlight < 2) {
      const next = pending;
      pending = null;
      send(next);
    }
  }
}

// Pictures are put on screen one after another: a new `src` while the last one loads would abort that load.
let showing = Promise.resolve();
function show(blob, job, ms) {
  showing = showing.then(() => display(blob, job, ms));
  return showing;
}

function display(blob, job, ms) {
  const s = job.seq;
  if (s < shown) return Promise.resolve(); // a later picture got there first
  return new Promise((resolve) => {
    const next = URL.createObjectURL(blob);
    view.onload = () => {
      if (pictureUrl) URL.revokeObjectURL(pictureUrl);
      pictureUrl = next;
      shown = s;
      $('download').href = next;
      $('download').download = downloadName(job.file);
      view.dataset.seq = String(s);
      if (s === seq) {
        view.dataset.state = 'ready';
        $('message').textContent = '';
      }
      const f = files[job.file];
      if (f) $('frame').style.setProperty('--aspect', String(f.width / f.height));
      $('status').textContent = f ? `${f.name}, ${f.width}×${f.height}` + (ms !== null ? `, rendered in ${Math.round(ms)} ms` : '') : '';
      resolve();
    };
    view.onerror = () => {
      URL.revokeObjectURL(next);
      resolve();
    };
    view.src = next;
  });
}

function downloadName(file) {
  const f = files[file];
  const stem = f ? f.name.replace(/\.[^.]*$/, '') : 'eyeadapt';
  let name = stem;
  if (state.sceneLuminance !== null) name += `_L${sig(state.sceneLuminance)}`;
  if (state.acuity) name += '_acuity';
  if (state.glare) name += state.glareAge !== DEFAULTS.glareAge ? `_glare${sig(state.glareAge)}y` : '_glare';
  if (state.blueShift) name += '_blue';
  if (state.time) name += `_t${sig(state.t)}s_after${sig(state.before)}`;
  return `${name}.png`;
}

// ---- the plain exposure ----
let exposureUrl = null;
let exposureKey = '';
async function updateExposure() {
  const frame = $('frame');
  frame.classList.toggle('split', state.compare === 'split');
  frame.classList.toggle('flipped', state.compare === 'flip');
  $('divider').hidden = state.compare !== 'split';
  $('exposure').hidden = state.compare === 'model';
  const label = $('compare-label');
  label.hidden = state.compare === 'model';
  label.textContent = state.compare === 'split' ? 'plain exposure | eyeadapt' : 'plain exposure';
  frame.style.setProperty('--split', `${100 * state.split}%`);
  if (state.compare === 'model') return;
  const href = withOptions('/api/exposure', { stops: String(state.stops) });
  // The model's options do not change the exposure: the same file and stops are the same picture.
  const model = ['scene_luminance', 'display_adaptation', 'highlights', 'display', 'filter', 'acuity', 'glare', 'blue_shift',
    'fov', 'glare_age', 'glare_pigment', 't', 'before', 'time_course'];
  const key = href.replace(new RegExp(`&(${model.join('|')})=[^&]*`, 'g'), '');
  if (key === exposureKey) return;
  exposureKey = key;
  const r = await fetch(href);
  if (!r.ok || key !== exposureKey) return;
  const next = URL.createObjectURL(await r.blob());
  $('exposure').src = next;
  if (exposureUrl) URL.revokeObjectURL(exposureUrl);
  exposureUrl = next;
}

// ---- the pixel probe: one request at a time, the latest position waits ----
let probeBusy = false;
let probeNext = null;
function probeAt(ev) {
  const rect = view.getBoundingClientRect();
  const f = files[state.file];
  if (!f || rect.width === 0) return;
  const x = Math.floor(((ev.clientX - rect.left) / rect.width) * f.width);
  const y = Math.floor(((ev.clientY - rect.top) / rect.height) * f.height);
  if (x < 0 || y < 0 || x >= f.width || y >= f.height) return;
  probeNext = { x, y };
  if (!probeBusy) probe();
}
async function probe() {
  if (!probeNext) return;
  const { x, y } = probeNext;
  probeNext = null;
  probeBusy = true;
  try {
    const r = await fetch(withOptions('/api/pixel', { x: String(x), y: String(y) }));
    if (r.ok) {
      const p = await r.json();
      $('probe-xy').textContent = `${p.x}, ${p.y}`;
      $('probe-scene').textContent = `${sig(p.scene_cd_m2)} cd/m²`;
      $('probe-cone').textContent = `${sig(p.adaptation_cone_cd_m2)} cd/m²`;
      $('probe-rod').textContent = `${sig(p.adaptation_rod_cd_m2)} cd/m²`;
      $('probe-mesopic').textContent = p.mesopic.toFixed(3);
    }
  } finally {
    probeBusy = false;
    if (probeNext) probe();
  }
}

// ---- controls ----
function logSlider(slider, field, get, set, format = sig) {
  const sync = () => {
    const v = get();
    slider.value = String(Math.log10(v));
    field.value = format(v);
  };
  slider.addEventListener('input', () => {
    set(10 ** Number(slider.value));
    field.value = format(get());
    changed();
  });
  field.addEventListener('change', () => {
    const v = field === $('time-value') ? parseDuration(field.value) : Number(field.value);
    if (isFinite(v) && v > 0) {
      set(v);
      changed();
    }
    sync();
  });
  return sync;
}

const fileLuminance = () => (files[state.file] ? files[state.file].log_average_cd_m2 : 1);
const syncScene = logSlider($('scene-luminance'), $('scene-luminance-value'),
  () => (state.sceneLuminance === null ? fileLuminance() : state.sceneLuminance), (v) => { state.sceneLuminance = v; });
const syncDisplay = logSlider($('display-adaptation'), $('display-adaptation-value'),
  () => (state.displayAdaptation === null ? DEFAULTS.displayAdaptation : state.displayAdaptation),
  (v) => { state.displayAdaptation = v; });
const syncTime = logSlider($('time'), $('time-value'), () => state.t, (v) => { state.t = v; }, duration);
const syncBefore = logSlider($('before'), $('before-value'), () => state.before, (v) => { state.before = v; });

function syncAll() {
  syncScene();
  syncDisplay();
  syncTime();
  syncBefore();
  $('highlights').value = state.highlights;
  $('stage').value = state.stage;
  $('filter').value = state.filter;
  $('time-on').checked = state.time;
  $('time-controls').disabled = !state.time;
  $('time-course').value = state.timeCourse;
  $('acuity').checked = state.acuity;
  $('glare').checked = state.glare;
  $('blue-shift').checked = state.blueShift;
  $('fov-controls').disabled = !(state.acuity || state.glare);
  $('glare-controls').hidden = !state.glare;
  for (const [id, key] of NUMBERS) if (document.activeElement !== $(id)) $(id).value = String(state[key]);
  $('stops').value = String(state.stops);
  $('stops-value').textContent = String(state.stops);
  for (const r of document.querySelectorAll('input[name=compare]')) r.checked = r.value === state.compare;
  for (const b of document.querySelectorAll('#files button')) b.setAttribute('aria-current', String(Number(b.dataset.index) === state.file));
}

function changed() {
  syncAll();
  requestRender();
  updateExposure();
  if ($('plots').open) loadPlots();
}

function selectFile(i) {
  if (i < 0 || i >= files.length || i === state.file) return;
  state.file = i;
  exposureKey = '';
  changed();
}

$('scene-own').addEventListener('click', () => { state.sceneLuminance = null; changed(); });
$('highlights').addEventListener('change', (e) => { state.highlights = e.target.value; changed(); });
$('stage').addEventListener('change', (e) => { state.stage = e.target.value; changed(); });
$('filter').addEventListener('change', (e) => { state.filter = e.target.value; changed(); });
$('time-on').addEventListener('change', (e) => { state.time = e.target.checked; changed(); });
$('time-course').addEventListener('change', (e) => { state.timeCourse = e.target.value; changed(); });
$('acuity').addEventListener('change', (e) => { state.acuity = e.target.checked; changed(); });
$('glare').addEventListener('change', (e) => { state.glare = e.target.checked; changed(); });
$('blue-shift').addEventListener('change', (e) => { state.blueShift = e.target.checked; changed(); });
// The number fields: any number is sent, and one out of range is answered with the command line's message.
for (const [id, key] of NUMBERS) {
  $(id).addEventListener('change', () => {
    const v = $(id).value.trim() === '' ? NaN : Number($(id).value);
    if (isFinite(v) && v !== state[key]) {
      state[key] = v;
      changed();
    } else {
      $(id).value = String(state[key]);
    }
  });
}
$('stops').addEventListener('input', (e) => { state.stops = Number(e.target.value); syncAll(); updateExposure(); });
for (const r of document.querySelectorAll('input[name=compare]')) {
  r.addEventListener('change', () => { state.compare = r.value; syncAll(); updateExposure(); });
}
$('reset').addEventListener('click', reset);
function reset() {
  Object.assign(state, { sceneLuminance: null, displayAdaptation: null, highlights: DEFAULTS.highlights,
    stage: DEFAULTS.stage,
    filter: DEFAULTS.filter, time: false, t: 60, before: 1000, timeCourse: DEFAULTS.timeCourse, ...HUMAN, stops: 0 });
  exposureKey = '';
  changed();
}

// Split: drag anywhere on the picture with the button down.
let dragging = false;
const frame = $('frame');
frame.addEventListener('pointerdown', (e) => { if (state.compare === 'split') { dragging = true; moveSplit(e); } });
window.addEventListener('pointerup', () => { dragging = false; });
frame.addEventListener('pointermove', (e) => {
  if (dragging) moveSplit(e);
  probeAt(e);
});
function moveSplit(e) {
  const rect = frame.getBoundingClientRect();
  state.split = Math.min(1, Math.max(0, (e.clientX - rect.left) / rect.width));
  frame.style.setProperty('--split', `${100 * state.split}%`);
}

// Plots: loaded when the panel is opened (the experiments take a few seconds the first time).
function loadPlots() {
  const la = state.displayAdaptation === null ? DEFAULTS.displayAdaptation : state.displayAdaptation;
  for (const name of ['tvi', 'curves_dark', 'light']) {
    const extra = { name };
    if (name !== 'curves_dark' && state.displayAdaptation !== null) extra.display_adaptation = String(la);
    const href = url('/api/plot', extra);
    if ($(`plot-${name}`).getAttribute('src') !== href) $(`plot-${name}`).src = href;
  }
}
$('plots').addEventListener('toggle', () => { if ($('plots').open) loadPlots(); });

// Help.
const help = $('help');
$('help-button').addEventListener('click', () => { help.hidden = false; });
$('help-close').addEventListener('click', () => { help.hidden = true; });

// Keyboard.
const STEP = 10 ** 0.1;
window.addEventListener('keydown', (e) => {
  // A focused field or list keeps its own keys (a slider moves with the arrows).
  if (e.target instanceof HTMLInputElement && e.target.type !== 'checkbox' && e.target.type !== 'radio') return;
  if (e.target instanceof HTMLSelectElement) return;
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  const scene = () => (state.sceneLuminance === null ? fileLuminance() : state.sceneLuminance);
  const adaptation = () => (state.displayAdaptation === null ? DEFAULTS.displayAdaptation : state.displayAdaptation);
  const actions = {
    ArrowLeft: () => selectFile(state.file - 1),
    ArrowRight: () => selectFile(state.file + 1),
    ArrowUp: () => { state.sceneLuminance = scene() * (e.shiftKey ? 10 : STEP); changed(); },
    ArrowDown: () => { state.sceneLuminance = scene() / (e.shiftKey ? 10 : STEP); changed(); },
    '[': () => { state.displayAdaptation = adaptation() / STEP; changed(); },
    ']': () => { state.displayAdaptation = adaptation() * STEP; changed(); },
    t: () => { state.time = !state.time; changed(); },
    ',': () => { state.time = true; state.t = Math.max(0.1, state.t / 2); changed(); },
    '.': () => { state.time = true; state.t = Math.min(3600, state.t * 2); changed(); },
    c: () => { state.timeCourse = state.timeCourse === 'paper' ? 'fitted' : 'paper'; changed(); },
    e: () => { state.filter = state.filter === 'fast' ? 'exact' : 'fast'; changed(); },
    h: () => { state.highlights = state.highlights === 'shoulder' ? 'clip' : 'shoulder'; changed(); },
    m: () => { state.stage = state.stage === 'adapted' ? 'paper' : 'adapted'; changed(); },
    a: () => { state.acuity = !state.acuity; changed(); },
    g: () => { state.glare = !state.glare; changed(); },
    b: () => { state.blueShift = !state.blueShift; changed(); },
    s: () => { state.compare = state.compare === 'split' ? 'model' : 'split'; syncAll(); updateExposure(); },
    f: () => { state.compare = state.compare === 'flip' ? 'model' : 'flip'; syncAll(); updateExposure(); },
    d: () => $('download').click(),
    p: () => { $('plots').open = !$('plots').open; },
    r: reset,
    '?': () => { help.hidden = !help.hidden; },
    Escape: () => { help.hidden = true; },
  };
  const act = actions[e.key];
  if (act) {
    e.preventDefault();
    act();
  }
});

// Start: the files, then the first picture.
async function start() {
  const r = await fetch(url('/api/files'));
  if (!r.ok) {
    $('message').textContent = `${r.status}: ${(await r.text()).trim()}`;
    view.dataset.state = 'error';
    return;
  }
  files = await r.json();
  const list = $('files');
  for (const f of files) {
    const li = document.createElement('li');
    const b = document.createElement('button');
    b.type = 'button';
    b.dataset.index = String(f.index);
    b.textContent = f.name;
    const size = document.createElement('small');
    size.textContent = `${f.width}×${f.height}`;
    b.append(size);
    b.title = `log-average ${sig(f.log_average_cd_m2)} cd/m² (${f.calibration})`;
    b.addEventListener('click', () => selectFile(f.index));
    li.append(b);
    list.append(li);
  }
  changed();
}
start();
