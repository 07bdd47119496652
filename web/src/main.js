// The page: wires the archive browser, the query form, the ranked results, the two skeleton
// players, their timelines and the heat map together. One play cursor p walks the alignment
// path of the chosen comparison; the query player shows path[p][0] and the match player
// path[p][1], so poses the measure aligned play together. Before a result is chosen the path
// is simply the query's own frames.

import * as api from './api.js';
import { ArchiveBrowser, labelText } from './archive.js';
import { SkeletonPlayer } from './player.js';
import { Timeline } from './timeline.js';
import { HeatMap } from './heatmap.js';
import { LabelPanel } from './labels.js';

const $ = (id) => document.getElementById(id);

const state = {
  query: null, // {ref, name, frames, fps, joints}
  where: '', // the archive filter as last applied
  run: null, // the request of the ranked results on screen
  results: [],
  match: null, // {result, compare, poses}
  path: [], // [[qframe, mframe|null], ...]
  p: 0, // play cursor: an index into path (fractional while playing)
  playing: false,
  speed: 1,
  rate: 30, // path steps per second at speed 1
  token: 0, // the latest comparison request; older replies are dropped
};

const queryPlayer = new SkeletonPlayer($('query-player'), { color: '#3b6fb6' });
const matchPlayer = new SkeletonPlayer($('match-player'), { color: '#c0572b' });
const queryTimeline = new Timeline($('query-timeline'), {
  color: '#3b6fb6',
  onSeek: (frame) => seekFrame(0, frame),
});
const matchTimeline = new Timeline($('match-timeline'), {
  color: '#c0572b',
  onSeek: (frame) => seekFrame(1, frame),
});
const heatMap = new HeatMap($('heatmap'), { onSeek: (index) => seek(index) });
const poseCache = new Map();

function setStatus(message, kind = 'info') {
  const el = $('status');
  el.textContent = message;
  el.className = kind;
}

function showError(err) {
  console.error(err);
  if (err.status === 401) {
    askForToken('the server no longer accepts the token: enter it again');
    return;
  }
  setStatus(err.message || String(err), 'error');
}

async function posesOf(ref) {
  const key = ref.upload !== undefined ? `u:${ref.upload}` : `m:${ref.id}`;
  if (!poseCache.has(key)) poseCache.set(key, api.getPoses(ref));
  try {
    return await poseCache.get(key);
  } catch (err) {
    poseCache.delete(key); // let a later click try again
    throw err;
  }
}

// "A:B" or empty; anything else is refused before it reaches the server.
function framesField() {
  const text = $('frames').value.trim();
  if (!text) return null;
  const match = /^(\d+):(\d+)$/.exec(text);
  if (!match || Number(match[1]) > Number(match[2])) {
    throw new Error(`frames: "${text}" is not A:B with A <= B (0-based, inclusive)`);
  }
  return { text, start: Number(match[1]), end: Number(match[2]) };
}

// ---- query -------------------------------------------------------------------------------

async function setQuery(query) {
  state.query = query;
  state.results = [];
  state.run = null;
  renderResults();
  clearMatch();
  $('query-name').textContent = query.name;
  labelPanel.show(query.motion || null);
  $('query-meta').textContent = `${query.ref.upload !== undefined ? 'uploaded · ' : ''}` +
    `${query.frames} frames · ${query.fps} Hz · ${query.joints} joints`;
  $('run').disabled = false;
  try {
    const poses = await posesOf(query.ref);
    if (state.query !== query) return;
    queryPlayer.setMotion(poses);
    $('query-caption').textContent = poses.name;
    useQueryPath();
  } catch (err) {
    showError(err);
  }
}

// Without a match the cursor plays the query's own frames (its A:B range when one is given).
function useQueryPath() {
  const frames = state.query?.frames || 0;
  let range = null;
  try {
    range = framesField();
  } catch {
    range = null;
  }
  const start = range ? Math.min(range.start, frames - 1) : 0;
  const end = range ? Math.min(range.end, frames - 1) : frames - 1;
  const path = [];
  for (let f = start; f <= end; f++) path.push([f, null]);
  queryTimeline.set(frames, range ? [start, end] : null);
  setPath(path, state.query?.fps || 30);
}

async function onUpload(event) {
  const file = event.target.files[0];
  event.target.value = ''; // the same file can be chosen again
  if (!file) return;
  setStatus(`uploading ${file.name}…`);
  try {
    const reply = await api.uploadClip(file);
    archive.select(null);
    await setQuery({
      ref: { upload: reply.upload },
      name: reply.name || file.name,
      frames: reply.frames,
      fps: reply.fps,
      joints: reply.joints,
    });
    setStatus(`uploaded ${reply.name || file.name} (${reply.frames} frames)`);
  } catch (err) {
    showError(err);
  }
}

async function runQuery() {
  if (!state.query) return;
  let frames;
  try {
    frames = framesField();
  } catch (err) {
    showError(err);
    return;
  }
  const request = {
    query: state.query.ref,
    measure: $('measure').value,
    // Integers: the server refuses 2.5 for k or slide rather than rounding it.
    k: Math.max(1, Math.floor(Number($('k').value)) || 10),
    where: $('use-filter').checked ? state.where : '',
    partial: $('partial').checked,
    slide: Math.max(0, Math.floor(Number($('slide').value)) || 0),
  };
  if (frames) request.frames = frames.text;
  $('run').disabled = true;
  setStatus(`running ${request.measure} query…`);
  try {
    const reply = await api.runQuery(request);
    state.run = request;
    state.results = reply.results || [];
    clearMatch();
    useQueryPath();
    renderResults(reply);
    setStatus(`${state.results.length} result${state.results.length === 1 ? '' : 's'}`);
  } catch (err) {
    showError(err);
  } finally {
    $('run').disabled = false;
  }
}

// ---- results -----------------------------------------------------------------------------

function segmentText(result) {
  const { start_frame: start, end_frame: end } = result;
  if (start === undefined || end === undefined || start < 0 || end < 0) return 'whole';
  return `${start}–${end}`;
}

function renderResults(reply) {
  const body = $('result-list');
  body.replaceChildren();
  if (!reply) {
    $('results-summary').textContent = '';
    return;
  }
  for (const result of state.results) {
    const row = document.createElement('tr');
    row.dataset.testid = 'result-row';
    row.dataset.rank = String(result.rank);
    row.dataset.motionId = String(result.motion_id);
    row.dataset.name = result.name;
    row.dataset.score = String(result.score);
    row.tabIndex = 0;
    const cells = [
      [String(result.rank), 'num'],
      [result.name, ''],
      [labelText(result.labels), 'muted'],
      [Number(result.score).toFixed(4), 'num'],
      [segmentText(result), ''],
    ];
    for (const [text, cls] of cells) {
      const cell = document.createElement('td');
      cell.textContent = text;
      if (cls) cell.className = cls;
      row.append(cell);
    }
    row.addEventListener('click', () => chooseResult(result, row));
    row.addEventListener('keydown', (event) => {
      if (event.key === 'Enter') chooseResult(result, row);
    });
    body.append(row);
  }
  const timing = reply.timing?.total_ms;
  const parts = [
    `${reply.measure || state.run.measure}`,
    reply.partial ? 'partial' : 'whole',
    `k ${reply.k ?? state.run.k}`,
  ];
  if (reply.where) parts.push(`where ${reply.where}`);
  if (reply.passed_filter !== undefined) parts.push(`${reply.passed_filter} passed the filter`);
  if (timing !== undefined) parts.push(`${Number(timing).toFixed(1)} ms`);
  $('results-summary').textContent = '· ' + parts.join(' · ');
  if (!state.results.length) {
    const row = document.createElement('tr');
    const cell = document.createElement('td');
    cell.colSpan = 5;
    cell.className = 'muted';
    cell.textContent = 'no motion passed the filter';
    row.append(cell);
    body.append(row);
  }
}

async function chooseResult(result, row) {
  const run = state.run;
  if (!run) return;
  for (const other of $('result-list').children) other.classList.toggle('selected', other === row);
  const token = ++state.token;
  setStatus(`comparing with ${result.name}…`);
  const request = {
    query: run.query,
    match: { id: result.motion_id },
    measure: run.measure,
    partial: run.partial,
    slide: run.slide,
    max_cells: 200,
  };
  if (run.frames) request.frames = run.frames;
  try {
    const [comparison, poses] = await Promise.all([
      api.compare(request),
      posesOf({ id: result.motion_id }),
    ]);
    if (token !== state.token) return;
    matchPlayer.setMotion(poses);
    state.match = { result, comparison, poses };
    $('match-caption').textContent = `${result.name} #${result.rank} · ` +
      `score ${Number(comparison.score).toFixed(4)}`;
    $('matrix-kind').textContent = comparison.matrix?.kind === 'distance' ? 'distance matrix'
      : 'similarity matrix';
    // A whole comparison has no segment (the server says -1): the whole match is matched.
    let start = comparison.start_frame ?? result.start_frame ?? -1;
    let end = comparison.end_frame ?? result.end_frame ?? -1;
    if (start < 0 || end < 0) [start, end] = [0, poses.frames - 1];
    matchTimeline.set(poses.frames, [start, end]);
    const path = comparison.path?.length ? comparison.path : result.path || [];
    if (comparison.matrix) heatMap.set(comparison.matrix, path);
    else heatMap.clear();
    // Match frames on the query timeline: the query frames the path covers.
    if (path.length) {
      const qs = path.map(([q]) => q);
      queryTimeline.set(state.query.frames, [Math.min(...qs), Math.max(...qs)]);
    }
    setPath(path, poses.fps || state.query.fps || 30);
    setStatus(`${result.name}: score ${Number(comparison.score).toFixed(4)}, ` +
      `${path.length} path points`);
    play(true);
  } catch (err) {
    if (token === state.token) showError(err);
  }
}

function clearMatch() {
  state.token++;
  state.match = null;
  matchPlayer.clear();
  matchTimeline.clear();
  heatMap.clear();
  $('match-caption').textContent = 'click a result';
  $('matrix-kind').textContent = 'local matrix';
  for (const row of $('result-list').children) row.classList.remove('selected');
}

// ---- playback ----------------------------------------------------------------------------

function setPath(path, fps) {
  state.path = path;
  state.p = 0;
  // The longer of the two aligned spans plays at its own frame rate; a DTW path has between
  // max(n, m) and n + m points, so stepping one point per frame would play too slowly.
  const span = (k) => {
    const values = path.map((point) => point[k]).filter((v) => v !== null && v !== undefined);
    return values.length ? Math.max(...values) - Math.min(...values) + 1 : 0;
  };
  const frames = Math.max(span(0), span(1), 1);
  state.rate = fps * (path.length / frames);
  const scrub = $('scrub');
  scrub.max = String(Math.max(0, path.length - 1));
  scrub.disabled = path.length < 2;
  $('play').disabled = path.length < 2;
  show(0);
}

function show(p) {
  const index = Math.max(0, Math.min(state.path.length - 1, Math.floor(p)));
  const point = state.path[index];
  if (!point) {
    $('cursor').textContent = '';
    return;
  }
  const [q, m] = point;
  queryPlayer.setFrame(q);
  queryTimeline.setFrame(q);
  if (m !== null && m !== undefined) {
    matchPlayer.setFrame(m);
    matchTimeline.setFrame(m);
  }
  heatMap.setIndex(state.match ? index : -1);
  $('scrub').value = String(index);
  $('cursor').textContent = `path ${index + 1}/${state.path.length} · query frame ${q}` +
    (m !== null && m !== undefined ? ` · match frame ${m}` : '');
}

function seek(index) {
  state.p = index;
  show(index);
}

// Seeks to the first path point showing the given frame of the query (k 0) or match (k 1).
function seekFrame(k, frame) {
  if (!state.path.length) return;
  let best = 0, bestDistance = Infinity;
  state.path.forEach((point, i) => {
    if (point[k] === null || point[k] === undefined) return;
    const d = Math.abs(point[k] - frame);
    if (d < bestDistance) {
      bestDistance = d;
      best = i;
    }
  });
  seek(best);
}

let lastTime = null;
function tick(time) {
  if (!state.playing) return;
  if (lastTime !== null && state.path.length > 1) {
    const dt = Math.min((time - lastTime) / 1000, 0.1);
    state.p += dt * state.rate * state.speed;
    if (state.p >= state.path.length) state.p = 0; // loop
    show(state.p);
  }
  lastTime = time;
  requestAnimationFrame(tick);
}

function play(on) {
  if (on && state.path.length < 2) on = false;
  if (on === state.playing) return;
  state.playing = on;
  $('play').textContent = on ? 'Pause' : 'Play';
  if (on) {
    lastTime = null;
    requestAnimationFrame(tick);
  }
}

// ---- wiring ------------------------------------------------------------------------------

const archive = new ArchiveBrowser(
  {
    info: $('archive-info'),
    filters: $('filters'),
    where: $('where'),
    apply: $('apply-filter'),
    clear: $('clear-filter'),
    count: $('motion-count'),
    list: $('motion-list'),
  },
  {
    onPick: (motion) => setQuery({
      ref: { id: motion.id },
      motion,
      name: motion.name,
      frames: motion.frames,
      fps: motion.fps,
      joints: motion.joints,
    }),
    onError: showError,
    onFilter: (where) => {
      state.where = where;
    },
  },
);

// The query motion's given and suggested labels; decisions only on a --write server.
const labelPanel = new LabelPanel($('query-labels'), {
  writable: () => archive.archive?.read_only === false,
  onChange: () => archive.refresh(),
  onStatus: (message) => setStatus(message),
  onError: showError,
});

$('upload').addEventListener('change', onUpload);
$('run').addEventListener('click', runQuery);
$('play').addEventListener('click', () => play(!state.playing));
$('scrub').addEventListener('input', (event) => {
  play(false);
  seek(Number(event.target.value));
});
$('speed').addEventListener('change', (event) => {
  state.speed = Number(event.target.value) || 1;
});
$('frames').addEventListener('change', () => {
  if (state.query && !state.match) useQueryPath();
});
document.addEventListener('keydown', (event) => {
  const typing = ['INPUT', 'SELECT', 'TEXTAREA'].includes(event.target.tagName);
  if (event.key === ' ' && !typing && !$('play').disabled) {
    event.preventDefault();
    play(!state.playing);
  }
});

// A small read-only hook for the end-to-end test (tests/web/e2e.mjs) and for the console.
window.mocapdbView = {
  queryJoints: () => queryPlayer.jointCount(),
  matchJoints: () => matchPlayer.jointCount(),
  pathIndex: () => Math.floor(state.p),
  pathLength: () => state.path.length,
  pathPoint: () => state.path[Math.floor(state.p)] || null,
  frames: () => ({ query: queryPlayer.frame, match: state.match ? matchPlayer.frame : null }),
  segment: () => (state.match ? matchTimeline.segment : null),
  heatMapCells: () => (heatMap.matrix ? heatMap.matrix.rows * heatMap.matrix.cols : 0),
  matrixKind: () => heatMap.matrix?.kind ?? null,
  playing: () => state.playing,
  pause: () => play(false),
  seek: (index) => seek(index),
};

// ---- token ------------------------------------------------------------------------------
// A server with --tokens answers 401 without a token (or with a revoked one): the page asks
// once, keeps the token for the tab (api.js) and loads the archive again.

function askForToken(message) {
  api.setToken('');
  $('login').hidden = false;
  $('archive-info').textContent = 'signed out';
  setStatus(message, 'error');
  $('token').focus();
}

$('login').addEventListener('submit', (event) => {
  event.preventDefault();
  const value = $('token').value.trim();
  if (!value) return;
  api.setToken(value);
  $('token').value = '';
  $('login').hidden = true;
  loadArchive();
});

function loadArchive() {
  setStatus('connecting…');
  archive.load().then(
    () => setStatus('ready'),
    (err) => {
      if (err.status === 401) {
        askForToken(api.token() ? 'the token was refused: enter another' : 'enter your token');
        return;
      }
      $('archive-info').textContent = 'archive unavailable';
      showError(err);
    },
  );
}

loadArchive();
