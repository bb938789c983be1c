// The placerec fleet view: reads the server's JSON (server/web_routes.h) and
// draws it. The loop feed follows a cursor, the id of the newest loop shown,
// as `placerec loops --follow` does: it asks for the loops after it every
// POLL_MS and, when the server cannot be reached (a restart), retries with a
// growing delay from the same cursor, so nothing is missed or shown twice.
'use strict';

const POLL_MS = 2000;            // loop feed
const STATS_MS = 5000;           // header figures and robots
const FIRST_LOOPS = 50;          // loops shown when the page opens
const MAX_CARDS = 100;           // loop cards kept in the feed
const PAGE = 100;                // loops asked for per poll
const BACKOFF_MS = [500, 10000]; // retry delay: from, doubling up to
const GAP = 8;                   // pixels between the two pictures of a loop
const MAX_CACHED = 400;          // scenes (and pictures) kept: the cards' and a few more
const TOKEN_KEY = 'placerec-operator-token';
const SVG = 'http://www.w3.org/2000/svg';

const state = {
  cursor: 0,                // newest loop id shown
  feedStarted: false,
  scenes: new Map(),        // scene id -> Promise of its JSON
  thumbnails: new Map(),    // scene id -> Promise of a blob: URL (the request needs the token)
  backoff: BACKOFF_MS[0],
  locked: false,            // waiting for a token
  timers: new Map(),        // task name -> its next run
  runs: new Map(),          // task name -> the function that runs it (every)
};

class HttpError extends Error {
  constructor(status, message) {
    super(message);
    this.status = status;
  }
}

// ---- requests ----

function token() { return sessionStorage.getItem(TOKEN_KEY) || ''; }

async function request(path) {
  const headers = {};
  if (token()) headers.Authorization = 'Bearer ' + token();
  let response;
  try {
    response = await fetch(path, { headers, cache: 'no-store' });
  } catch (e) {
    throw new HttpError(0, 'the server cannot be reached');
  }
  if (!response.ok) {
    let message = response.statusText;
    try { message = (await response.json()).error.message; } catch (e) { /* no JSON body */ }
    throw new HttpError(response.status, message);
  }
  return response;
}

async function getJson(path) { return (await request(path)).json(); }

// A refused token stops every poll and asks for another one.
function handleError(error) {
  if (error.status === 401 || error.status === 403) {
    lock(error.status === 401 && !token() ? '' :
      (error.status === 403 ? 'This token is not an operator\'s: ' : 'Refused: ') + error.message);
    return true;
  }
  return false;
}

function setConnection(kind, text) {
  const element = document.getElementById('connection');
  element.dataset.state = kind;
  element.textContent = text;
}

// ---- token ----

function lock(message) {
  state.locked = true;
  state.timers.forEach(clearTimeout);
  state.timers.clear();
  document.getElementById('view').hidden = true;
  document.getElementById('scene-view').hidden = true;
  document.getElementById('token-form').hidden = false;
  document.getElementById('token-error').textContent = message;
  setConnection('locked', 'token needed');
  document.getElementById('token').focus();
}

function unlock(event) {
  event.preventDefault();
  sessionStorage.setItem(TOKEN_KEY, document.getElementById('token').value.trim());
  document.getElementById('token').value = '';
  state.locked = false;
  state.scenes.clear();
  state.thumbnails.clear();
  document.getElementById('token-form').hidden = true;
  document.getElementById('view').hidden = false;
  start();
}

// ---- formatting ----

function el(tag, attributes = {}, ...children) {
  const element = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) element.setAttribute(key, value);
  for (const child of children) element.append(child);
  return element;
}

function svg(tag, attributes) {
  const element = document.createElementNS(SVG, tag);
  for (const [key, value] of Object.entries(attributes)) element.setAttribute(key, value);
  return element;
}

function pad(n) { return String(n).padStart(2, '0'); }

function formatTime(us) {
  const d = new Date(us / 1000);
  return `${d.getFullYear()}-${pad(d.getMonth() + 1)}-${pad(d.getDate())} ` +
    `${pad(d.getHours())}:${pad(d.getMinutes())}:${pad(d.getSeconds())}`;
}

function formatBytes(bytes) {
  const units = ['B', 'KB', 'MB', 'GB', 'TB'];
  let i = 0;
  while (bytes >= 1000 && i < units.length - 1) { bytes /= 1000; i++; }
  return `${bytes.toFixed(i === 0 ? 0 : 1)} ${units[i]}`;
}

function formatDuration(seconds) {
  const s = Math.floor(seconds);
  if (s < 60) return `${s} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${pad(s % 60)} s`;
  if (s < 86400) return `${Math.floor(s / 3600)} h ${pad(Math.floor(s / 60) % 60)} min`;
  return `${Math.floor(s / 86400)} d ${Math.floor(s / 3600) % 24} h`;
}

// The colour of the i-th matched pair: the golden-angle hues of show-loop.
function pairColour(i) { return `hsl(${(i * 137.508) % 360}, 90%, 48%)`; }

// ---- header and robots ----

async function refreshStats() {
  const stats = await getJson('/api/stats');
  const set = (id, text) => { document.getElementById(id).textContent = text; };
  set('stat-scenes', stats.scenes.toLocaleString('en'));
  set('stat-loops', stats.loops.toLocaleString('en'));
  set('stat-robots', stats.robots.toLocaleString('en'));
  set('stat-memory', formatBytes(stats.index_memory_bytes));
  set('stat-in-flight', String(stats.frames_in_flight));
  set('stat-uptime', formatDuration(stats.uptime_s));
  document.title = `placerec: ${stats.loops} loops, ${stats.robots} robots`;
}

async function refreshRobots() {
  const { robots } = await getJson('/api/robots');
  const rows = robots.map((r) => el('tr', { 'data-robot-id': r.robot_id },
    el('td', {}, r.robot_id), el('td', { class: 'number' }, String(r.frames)),
    el('td', {}, formatTime(r.last_capture_time_us)), el('td', { class: 'number' }, String(r.loops))));
  if (rows.length === 0) rows.push(el('tr', {}, el('td', { colspan: 4, class: 'empty' }, 'No frame stored yet.')));
  document.querySelector('#robots tbody').replaceChildren(...rows);
}

// Runs task now and every ms after it ends; refreshNow() runs it early (once
// more after the current run when one is going on).
function every(name, ms, task) {
  const job = { busy: false, again: false };
  const run = async () => {
    clearTimeout(state.timers.get(name));
    if (state.locked) return;
    if (job.busy) {
      job.again = true;
      return;
    }
    job.busy = true;
    let refused = false;
    try {
      await task();
    } catch (error) {
      refused = handleError(error);
    } finally {
      job.busy = false;
    }
    if (refused || state.locked) return;
    state.timers.set(name, setTimeout(run, job.again ? 0 : ms));
    job.again = false;
  };
  state.runs.set(name, run);
  run();
}

// New loops came: the header and the robots table follow at once.
function refreshNow() { state.runs.forEach((run) => run()); }

// ---- scenes and pictures ----

// The cached promise for key, or a new one from make(); a failed one is
// asked again next time, and the oldest entries go beyond MAX_CACHED.
function cached(cache, key, make, forget = () => {}) {
  if (!cache.has(key)) {
    const promise = make();
    promise.catch(() => cache.delete(key));
    cache.set(key, promise);
    for (const [old, value] of cache) {
      if (cache.size <= MAX_CACHED) break;
      cache.delete(old);
      value.then(forget, () => {});
    }
  }
  return cache.get(key);
}

function sceneOf(id) { return cached(state.scenes, id, () => getJson(`/api/scenes/${id}`)); }

// A blob: URL of the scene's thumbnail (an <img src> could not send the token).
function thumbnailUrl(scene) {
  return cached(state.thumbnails, scene.scene_id,
    () => request(`/api/scenes/${scene.scene_id}/thumbnail.jpg`)
      .then((response) => response.blob())
      .then((blob) => URL.createObjectURL(blob)),
    (url) => URL.revokeObjectURL(url));
}

async function thumbnailImage(scene) {
  const image = el('img', { class: 'thumb', 'data-scene-id': scene.scene_id,
    alt: `scene ${scene.scene_id} of robot ${scene.robot_id}` });
  image.src = await thumbnailUrl(scene);
  await image.decode();
  image.addEventListener('click', () => { location.hash = `#scene/${scene.scene_id}`; });
  return image;
}

// A full-resolution box of `scene` in the coordinates of its picture placed at x0.
function boxOn(scene, image, x0, box) {
  const sx = image.naturalWidth / scene.width;
  const sy = image.naturalHeight / scene.height;
  return { x: x0 + box.x * sx, y: box.y * sy, w: Math.max(1, box.width * sx), h: Math.max(1, box.height * sy) };
}

function rect(b, colour, width, dashed) {
  const r = svg('rect', { x: b.x, y: b.y, width: b.w, height: b.h, fill: 'none', stroke: colour,
    'stroke-width': width });
  if (dashed) r.setAttribute('stroke-dasharray', '4 3');
  return r;
}

// Like show-loop and Fig. 4 of the paper: the earlier scene left, the frame
// that closed the loop right, each matched object pair in one colour, joined.
async function drawLoop(figure, loop) {
  const [left, right] = await Promise.all([sceneOf(loop.matched.scene_id), sceneOf(loop.scene_id)]);
  if (!left.has_thumbnail || !right.has_thumbnail) {
    figure.replaceChildren(el('p', { class: 'empty' }, 'No thumbnail stored for these scenes.'));
    return;
  }
  const [a, b] = await Promise.all([thumbnailImage(left), thumbnailImage(right)]);
  const width = a.naturalWidth + GAP + b.naturalWidth;
  const height = Math.max(a.naturalHeight, b.naturalHeight);
  const percent = (v, of) => `${(100 * v) / of}%`;
  figure.style.aspectRatio = `${width} / ${height}`;
  Object.assign(a.style, { left: '0', width: percent(a.naturalWidth, width), height: percent(a.naturalHeight, height) });
  Object.assign(b.style, { left: percent(a.naturalWidth + GAP, width), width: percent(b.naturalWidth, width),
    height: percent(b.naturalHeight, height) });
  const overlay = svg('svg', { viewBox: `0 0 ${width} ${height}`, preserveAspectRatio: 'none' });
  const place = (scene, image, x0) => new Map(scene.objects.map((o) => [o.index, boxOn(scene, image, x0, o.box)]));
  const leftBoxes = place(left, a, 0);
  const rightBoxes = place(right, b, a.naturalWidth + GAP);
  for (const box of [...leftBoxes.values(), ...rightBoxes.values()]) overlay.append(rect(box, '#b4b4b4', 1, false));
  loop.matched.matches.forEach((match, i) => {
    const p = leftBoxes.get(match.matched_object);
    const q = rightBoxes.get(match.query_object);
    if (!p || !q) return;
    const colour = pairColour(i);
    overlay.append(rect(p, colour, 2.5, false), rect(q, colour, 2.5, false),
      svg('line', { x1: p.x + p.w / 2, y1: p.y + p.h / 2, x2: q.x + q.w / 2, y2: q.y + q.h / 2, stroke: colour,
        'stroke-width': 2 }));
  });
  const label = (text, x) => {
    const span = el('span', { class: 'label' }, text);
    span.style.left = `calc(${percent(x, width)} + 4px)`;  // CSSOM: the page's CSP allows no inline style attribute
    return span;
  };
  figure.replaceChildren(a, b, overlay, label(`earlier: scene ${left.scene_id}`, 0),
    label(`now: scene ${right.scene_id}`, a.naturalWidth + GAP));
  figure.closest('.loop').dataset.drawn = 'true';
}

function sceneLink(id, robot) {
  return el('a', { href: `#scene/${id}` }, `scene ${id}`, ` (${robot})`);
}

function loopCard(loop) {
  const m = loop.matched;
  const figure = el('div', { class: 'pair' }, el('p', { class: 'empty' }, 'loading the pictures'));
  const objects = m.matches.length === 1 ? '1 object' : `${m.matches.length} objects`;
  const card = el('article', { class: 'loop', 'data-loop-id': loop.loop_id },
    el('h3', {}, `Loop ${loop.loop_id}: `, sceneLink(loop.scene_id, loop.robot_id), ' is the place of ',
      sceneLink(m.scene_id, m.robot_id)),
    figure,
    el('p', { class: 'facts' }, `Score ${m.score.toFixed(2)}, ${m.inliers} inliers, ${objects} matched. ` +
      `Found ${formatTime(loop.found_time_us)}; captured ${formatTime(m.capture_time_us)} (left) and ` +
      `${formatTime(loop.capture_time_us)} (right).`));
  drawLoop(figure, loop).catch((error) => {
    if (!handleError(error)) figure.replaceChildren(el('p', { class: 'error' }, `No picture: ${error.message}`));
  });
  return card;
}

// ---- the loop feed ----

// Inserts a loop card in id order (newest on top), once.
function addLoop(loop, fresh) {
  const feed = document.getElementById('loops');
  if (feed.querySelector(`article[data-loop-id="${loop.loop_id}"]`)) return;
  feed.querySelector(':scope > .empty')?.remove();
  const card = loopCard(loop);
  if (fresh) {
    card.classList.add('new');
    card.addEventListener('animationend', () => card.classList.remove('new'), { once: true });
  }
  const later = [...feed.children].find((c) => Number(c.dataset.loopId) < loop.loop_id);
  feed.insertBefore(card, later || null);
  while (feed.children.length > MAX_CARDS) feed.lastElementChild.remove();
  if (loop.loop_id > state.cursor) state.cursor = loop.loop_id;
  feed.dataset.cursor = String(state.cursor);
}

async function pollLoops() {
  if (!state.feedStarted) {
    const { loops } = await getJson(`/api/loops?order=newest&limit=${FIRST_LOOPS}`);
    loops.reverse().forEach((loop) => addLoop(loop, false));
    state.feedStarted = true;
  }
  for (;;) {
    const { loops } = await getJson(`/api/loops?after=${state.cursor}&limit=${PAGE}`);
    loops.forEach((loop) => addLoop(loop, true));
    if (loops.length > 0) refreshNow();
    if (loops.length < PAGE) return;
  }
}

function followLoops() {
  const run = async () => {
    if (state.locked) return;
    let delay = POLL_MS;
    try {
      await pollLoops();
      state.backoff = BACKOFF_MS[0];
      setConnection('live', `live, updated ${formatTime(Date.now() * 1000).slice(11)}`);
    } catch (error) {
      if (handleError(error)) return;
      delay = state.backoff;
      state.backoff = Math.min(state.backoff * 2, BACKOFF_MS[1]);
      setConnection('retrying', `${error.message}; retrying in ${(delay / 1000).toFixed(1)} s`);
    }
    if (!state.locked) state.timers.set('loops', setTimeout(run, delay));
  };
  run();
}

// ---- the scene view ----

async function showScene(id) {
  const view = document.getElementById('scene-view');
  view.hidden = false;
  document.getElementById('scene-title').textContent = `Scene ${id}`;
  const facts = document.getElementById('scene-facts');
  facts.textContent = 'loading';
  const picture = document.getElementById('scene-picture');
  picture.replaceChildren();
  document.querySelector('#scene-objects tbody').replaceChildren();
  document.getElementById('scene-loops').replaceChildren();
  let scene;
  try {
    scene = await sceneOf(id);
  } catch (error) {
    if (!handleError(error)) facts.textContent = `No such scene: ${error.message}`;
    return;
  }
  facts.textContent = `Robot ${scene.robot_id}, captured ${formatTime(scene.capture_time_us)}, ` +
    `received ${formatTime(scene.receive_time_us)}; ${scene.width} x ${scene.height} pixels, ` +
    `${scene.sift_keypoints} SIFT features of which ${scene.stored_descriptors} are kept in ` +
    `${scene.objects.length} salient objects.`;
  if (scene.has_thumbnail) {
    const image = await thumbnailImage(scene);
    const overlay = svg('svg', { viewBox: `0 0 ${image.naturalWidth} ${image.naturalHeight}` });
    scene.objects.forEach((o, i) => {
      const b = boxOn(scene, image, 0, o.box);
      const text = svg('text', { x: b.x + 3, y: b.y + 12, fill: pairColour(i), 'font-size': 11,
        'font-weight': 'bold' });
      text.textContent = String(o.index);
      overlay.append(rect(b, pairColour(i), 2, !o.index_object), text);
    });
    picture.replaceChildren(image, overlay);
  }
  document.querySelector('#scene-objects tbody').replaceChildren(...scene.objects.map((o) => el('tr', {},
    el('td', {}, String(o.index)), el('td', {}, `${o.box.x}, ${o.box.y}, ${o.box.width} x ${o.box.height}`),
    el('td', { class: 'number' }, String(Math.round(o.area))), el('td', { class: 'number' }, o.saliency.toFixed(2)),
    el('td', { class: 'number' }, String(o.sift_count)), el('td', {}, o.index_object ? 'yes' : 'no'),
    el('td', {}, o.landmark_scene_id ? `scene ${o.landmark_scene_id}, object ${o.landmark_object}` : ''))));
  const loops = document.getElementById('scene-loops');
  if (scene.loops.length === 0) loops.append(el('p', { class: 'empty' }, 'No loop joins this scene.'));
  scene.loops.forEach((loop) => loops.append(loopCard(loop)));
}

function route() {
  const match = /^#scene\/(\d{1,15})$/.exec(location.hash);
  if (match) {
    showScene(Number(match[1]));
  } else {
    document.getElementById('scene-view').hidden = true;
  }
}

// ---- start ----

function start() {
  every('stats', STATS_MS, refreshStats);
  every('robots', STATS_MS, refreshRobots);
  followLoops();
  route();
}

document.getElementById('token-form').addEventListener('submit', unlock);
document.getElementById('scene-close').addEventListener('click', (event) => {
  event.preventDefault();
  location.hash = '';
});
window.addEventListener('hashchange', route);
start();
