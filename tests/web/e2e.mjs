// End-to-end test of the mocapdb browser view (issue 8) in Debian's headless Chromium, driven
// by playwright-core. scripts/web_test.sh builds the demo archive, starts `mocapdb serve` and
// runs this file; it can also be run by hand against any server on the demo archive:
//
//   node e2e.mjs --url http://127.0.0.1:PORT/ --bvh DEMO/bvh [--screenshot page.png]
//     [--token TOKEN]
//
// With --token (MOCAPDB_TOKEN) the server is one started with --tokens (scripts/web_test.sh
// serves HTTPS with a certificate it makes, trusted by node through NODE_EXTRA_CA_CERTS): the
// test checks the API refuses a request without the token, then signs in through the page's
// token prompt, and that a reload of the tab keeps the token (sessionStorage).
//
// (or MOCAPDB_URL, MOCAPDB_DEMO_BVH, MOCAPDB_SCREENSHOT). It checks, through the page's own
// controls: the archive list; a whole A-LTK query of demo_walk_normal_001 with k 5 (5 rows,
// walks first, scores descending, rows equal to the API's reply to the request the page sent,
// fetched again by the test); a chosen result playing as two skeletons (joint counts through
// window.mocapdbView, non-blank WebGL pixels in each player's own colour), the heat map and the
// timeline; a partial DTW query of a wave clip's frames 20:49 (segments shown and marked); and
// an uploaded BVH as the query. Exits 1 with "e2e: FAIL: ..." on the first failed check.

import { chromium } from 'playwright-core';
import { mkdtempSync, rmSync, existsSync, readdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';

const started = Date.now();

function option(name, envName) {
  const i = process.argv.indexOf(`--${name}`);
  if (i >= 0 && i + 1 < process.argv.length) return process.argv[i + 1];
  return process.env[envName] || '';
}

const baseUrl = option('url', 'MOCAPDB_URL').replace(/\/?$/, '/');
const bvhDir = option('bvh', 'MOCAPDB_DEMO_BVH');
const screenshotPath = option('screenshot', 'MOCAPDB_SCREENSHOT');
const chromiumPath = option('chromium', 'MOCAPDB_CHROMIUM') || '/usr/bin/chromium';
const token = option('token', 'MOCAPDB_TOKEN');
// Suggested labels (issue 21): a server with --write and one read-only on an archive with
// suggestions (scripts/web_test.sh), both taking the write token; checked only when given.
const writeUrl = option('write-url', 'MOCAPDB_WRITE_URL');
const readUrl = option('read-url', 'MOCAPDB_READ_URL');
const writeToken = option('write-token', 'MOCAPDB_WRITE_TOKEN');
const kTimeoutMs = 20000;

if (baseUrl === '/' || !bvhDir) {
  console.error('usage: node e2e.mjs --url http://127.0.0.1:PORT/ --bvh DEMO_BVH_DIR ' +
    '[--screenshot FILE.png] [--chromium PATH]');
  process.exit(2);
}

class CheckFailed extends Error {}
let checks = 0;
function check(condition, message) {
  if (!condition) throw new CheckFailed(message);
  checks++;
  console.log(`ok ${checks} - ${message}`);
}

async function api(method, urlPath, body) {
  const headers = body === undefined ? {} : { 'Content-Type': 'application/json' };
  if (token) headers.Authorization = `Bearer ${token}`;
  const response = await fetch(new URL(urlPath, baseUrl), {
    method,
    headers,
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await response.text();
  if (!response.ok) throw new CheckFailed(`${method} ${urlPath}: ${response.status} ${text}`);
  return JSON.parse(text);
}

// Fractions of a canvas's pixels that differ from its background, and that are bluish /
// orange (the query's and the match's bone colours), read in the page after a render.
async function canvasPixels(page, testid) {
  return page.evaluate((id) => {
    const source = document.querySelector(`[data-testid="${id}"]`);
    if (!source || !source.width || !source.height) return null;
    const copy = document.createElement('canvas');
    copy.width = source.width;
    copy.height = source.height;
    const g = copy.getContext('2d');
    g.drawImage(source, 0, 0);
    const data = g.getImageData(0, 0, copy.width, copy.height).data;
    const background = [data[0], data[1], data[2], data[3]];
    let differ = 0, blue = 0, orange = 0;
    const colours = new Set();
    for (let i = 0; i < data.length; i += 4) {
      const [r, gg, b, a] = [data[i], data[i + 1], data[i + 2], data[i + 3]];
      if (Math.abs(r - background[0]) + Math.abs(gg - background[1]) +
          Math.abs(b - background[2]) + Math.abs(a - background[3]) > 24) differ++;
      if (b > r + 40) blue++;
      if (r > b + 60 && r > gg + 20) orange++;
      if (colours.size < 1000) colours.add((r << 16) | (gg << 8) | b);
    }
    const n = data.length / 4;
    return { differ: differ / n, blue: blue / n, orange: orange / n, colours: colours.size,
      width: copy.width, height: copy.height };
  }, testid);
}

const view = (page, name, ...args) =>
  page.evaluate(([n, a]) => window.mocapdbView[n](...a), [name, args]);

async function waitView(page, expression, what) {
  // Polled from here: page.waitForFunction with a string evaluates it with eval inside the
  // page, which the server's Content-Security-Policy (script-src 'self') rightly forbids.
  try {
    const deadline = Date.now() + kTimeoutMs;
    while (!(await page.evaluate(expression))) {
      if (Date.now() > deadline) throw new Error('timed out');
      await page.waitForTimeout(50);
    }
  } catch (err) {
    const status = await page.textContent('[data-testid="status"]').catch(() => '');
    throw new CheckFailed(`${what} (${err.message.split('\n')[0]}; page status: "${status}")`);
  }
}

// Reads the results table as the user sees it.
async function resultRows(page) {
  return page.$$eval('[data-testid="result-row"]', (rows) => rows.map((row) => ({
    rank: Number(row.dataset.rank),
    motionId: Number(row.dataset.motionId),
    name: row.dataset.name,
    score: Number(row.dataset.score),
    cells: [...row.children].map((cell) => cell.textContent),
  })));
}

// Runs the page's query with the form as set and returns [the request body it sent, rows].
async function runFromPage(page, expectedRows) {
  const [request] = await Promise.all([
    page.waitForRequest((r) => r.url().endsWith('/api/query') && r.method() === 'POST',
      { timeout: kTimeoutMs }),
    page.click('[data-testid="run"]'),
  ]);
  await waitView(page,
    `document.querySelectorAll('[data-testid="result-row"]').length === ${expectedRows}`,
    `${expectedRows} result rows appear`);
  return [request.postDataJSON(), await resultRows(page)];
}

function sameRows(rows, reply, what) {
  check(rows.length === reply.results.length,
    `${what}: the table has as many rows as the API's results (${reply.results.length})`);
  rows.forEach((row, i) => {
    const r = reply.results[i];
    if (row.rank !== r.rank || row.motionId !== r.motion_id || row.name !== r.name ||
        row.score !== r.score || row.cells[3] !== Number(r.score).toFixed(4)) {
      throw new CheckFailed(`${what}: row ${i + 1} is ${JSON.stringify(row)}, the API says ` +
        `rank ${r.rank} ${r.name} (id ${r.motion_id}) score ${r.score}`);
    }
  });
  check(true, `${what}: every row equals the API's result (rank, id, name, score)`);
}

async function chooseFirstResult(page, what) {
  await page.click('[data-testid="result-row"] >> nth=0');
  await waitView(page, 'window.mocapdbView.matchJoints() > 0 && window.mocapdbView.heatMapCells() > 0',
    `${what}: the match player and the heat map fill after clicking the first result`);
}

async function checkPlayers(page, what) {
  const queryJoints = await view(page, 'queryJoints');
  const matchJoints = await view(page, 'matchJoints');
  check(queryJoints > 0 && matchJoints > 0,
    `${what}: both players show skeletons (${queryJoints} and ${matchJoints} joints)`);
  const pathLength = await view(page, 'pathLength');
  check(pathLength > 1, `${what}: the alignment path has ${pathLength} points`);
  const q = await canvasPixels(page, 'query-player');
  const m = await canvasPixels(page, 'match-player');
  check(q && q.differ > 0.002 && q.blue > 0.0005,
    `${what}: the query canvas is not blank (${fmt(q?.differ)} drawn, ${fmt(q?.blue)} blue bones)`);
  check(m && m.differ > 0.002 && m.orange > 0.0005,
    `${what}: the match canvas is not blank (${fmt(m?.differ)} drawn, ${fmt(m?.orange)} orange bones)`);
  const h = await canvasPixels(page, 'heatmap');
  check(h && h.colours > 20 && h.differ > 0.3,
    `${what}: the heat map is drawn (${h?.colours} colours over ${fmt(h?.differ)} of it)`);
  const t = await canvasPixels(page, 'match-timeline');
  check(t && t.differ > 0.02, `${what}: the match timeline is drawn`);
}

// The play cursor moves, and both players show the frames of the path point under it.
async function checkSync(page, what) {
  await page.evaluate(() => window.mocapdbView.seek(0));
  const wasPlaying = await view(page, 'playing');
  if (!wasPlaying) await page.click('[data-testid="play"]');
  await page.waitForTimeout(700);
  await view(page, 'pause');
  const index = await view(page, 'pathIndex');
  const point = await view(page, 'pathPoint');
  const frames = await view(page, 'frames');
  check(index > 0, `${what}: playing moves the cursor along the path (to point ${index})`);
  check(frames.query === point[0] && frames.match === point[1],
    `${what}: the players show path[${index}] = [${point}] (query frame ${frames.query}, ` +
    `match frame ${frames.match})`);
}

const fmt = (x) => (x === undefined ? '?' : `${(x * 100).toFixed(1)}%`);

async function apiAt(base, bearer, method, urlPath) {
  const response = await fetch(new URL(urlPath, base), {
    method,
    headers: bearer ? { Authorization: `Bearer ${bearer}` } : {},
  });
  const text = await response.text();
  if (!response.ok) throw new CheckFailed(`${method} ${base}${urlPath}: ${response.status} ${text}`);
  return JSON.parse(text);
}

const count = (page, selector) => page.$$eval(selector, (els) => els.length);

// The suggested labels of the archive at `base`, in a page of its own (its own origin, so the
// page asks for the token again): shown apart from the given labels with their confidence; on a
// --write server Accept makes one a given label and Reject removes another, the API agreeing;
// on a read-only server there are no buttons.
async function checkSuggestions(context, base, writable, pageErrors) {
  const what = writable ? '--write server' : 'read-only server';
  const listing = await apiAt(base, writeToken, 'GET', 'api/motions');
  const suggested = listing.motions.filter((m) => m.suggested_labels?.content);
  check(suggested.length === 2 && suggested.every((m) => !m.labels.content),
    `${what}: the archive has 2 motions with a suggested content and no given one`);
  const page = await context.newPage();
  page.on('pageerror', (err) => pageErrors.push(err.message));
  page.on('console', (msg) => {
    if (msg.type() === 'error') pageErrors.push(`console (${what}): ${msg.text()}`);
  });
  const errorsAtStart = pageErrors.length; // the page's own 401 before it asks for the token
  await page.goto(base, { waitUntil: 'load' });
  await waitView(page, `!document.querySelector('[data-testid="login"]').hidden`,
    `${what}: the page asks for a token`);
  await page.fill('[data-testid="token"]', writeToken);
  await page.click('[data-testid="login-submit"]');
  await waitView(page, `document.querySelectorAll('[data-testid="motion-row"]').length === ` +
    `${listing.motions.length}`, `${what}: the archive list loads`);
  pageErrors.splice(errorsAtStart);
  const marks = await page.$$eval('[data-testid="row-suggested"]',
    (els) => els.map((el) => [Number(el.closest('tr').dataset.motionId), el.textContent]));
  check(marks.length === 2 && suggested.every((m) =>
    marks.some(([id, text]) => id === m.id && text === `${m.suggested_labels.content.value}?`)),
  `${what}: the list marks the suggested values apart (${marks.map((m) => m[1]).join(', ')})`);

  const [first, second] = suggested;
  const s = first.suggested_labels.content;
  await page.click(`[data-testid="motion-row"][data-motion-id="${first.id}"]`);
  const chip = `[data-testid="suggested-label"][data-key="content"]`;
  await waitView(page, `document.querySelector('${chip}') !== null`,
    `${what}: the query's suggested content is shown`);
  const shown = await page.$eval(chip,
    (el) => ({ value: el.dataset.value, text: el.querySelector('.text').textContent }));
  check(shown.value === s.value && shown.text.includes(`${Math.round(s.confidence * 100)} %`) &&
    await count(page, '[data-testid="given-label"][data-key="content"]') === 0,
  `${what}: the suggestion content≈${s.value} is shown apart from the given labels with its ` +
    `confidence ("${shown.text}")`);
  const buttons = await count(page, '[data-testid="accept-suggestion"], [data-testid="reject-suggestion"]');
  if (!writable) {
    check(buttons === 0, `${what}: no accept or reject buttons`);
    await page.close();
    return;
  }
  check(buttons === 2, `${what}: the suggestion has accept and reject buttons`);
  await page.click('[data-testid="accept-suggestion"][data-key="content"]');
  await waitView(page, `document.querySelector('${chip}') === null && document.querySelector(` +
    `'[data-testid="given-label"][data-key="content"]')?.dataset.value === '${s.value}'`,
  `${what}: after Accept content=${s.value} is a given label`);
  const accepted = await apiAt(base, writeToken, 'GET', `api/motions/${first.id}`);
  check(accepted.labels.content === s.value && !accepted.suggested_labels,
    `${what}: Accept stored content=${s.value} as a given label (the API agrees)`);
  await waitView(page, `document.querySelectorAll('[data-testid="row-suggested"]').length === 1`,
    `${what}: the list keeps one suggestion mark after Accept`);

  await page.click(`[data-testid="motion-row"][data-motion-id="${second.id}"]`);
  await waitView(page, `document.querySelector('${chip}')?.dataset.value === ` +
    `'${second.suggested_labels.content.value}'`, `${what}: the second suggestion is shown`);
  await page.click('[data-testid="reject-suggestion"][data-key="content"]');
  await waitView(page, `document.querySelector('${chip}') === null`,
    `${what}: after Reject the suggestion is gone`);
  const rejected = await apiAt(base, writeToken, 'GET', `api/motions/${second.id}`);
  check(!rejected.labels.content && !rejected.suggested_labels &&
    await count(page, '[data-testid="given-label"][data-key="content"]') === 0,
  `${what}: Reject removed the suggestion and gave no label (the API agrees)`);
  await page.close();
}

async function main() {
  const archive = await api('GET', 'api/archive');
  const listing = await api('GET', 'api/motions');
  const byName = new Map(listing.motions.map((m) => [m.name, m]));
  for (const name of ['demo_walk_normal_001', 'demo_wave_big_001']) {
    if (!byName.has(name)) throw new CheckFailed(`the archive has no ${name}: not the demo archive`);
  }
  const uploadFile = path.join(bvhDir, 'demo_squat_fast_002.bvh');
  if (!existsSync(uploadFile)) {
    throw new CheckFailed(`${uploadFile} is missing (files in ${bvhDir}: ` +
      `${readdirSync(bvhDir).length})`);
  }

  const profile = mkdtempSync(path.join(tmpdir(), 'mocapdb-e2e-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: chromiumPath,
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    viewport: { width: 1440, height: 900 },
    deviceScaleFactor: 1,
    // The test's own certificate (scripts/web_test.sh): Chromium is not told to trust it.
    ignoreHTTPSErrors: true,
  });
  const pageErrors = [];
  try {
    const page = context.pages()[0] || await context.newPage();
    page.on('pageerror', (err) => pageErrors.push(err.message));
    page.on('console', (msg) => {
      if (msg.type() === 'error') pageErrors.push(`console: ${msg.text()}`);
    });

    // Archive list (after signing in, on a server with tokens).
    const errorsAtStart = pageErrors.length; // the page's own 401 before it asks for the token
    await page.goto(baseUrl, { waitUntil: 'load' });
    if (token) {
      const refused = await fetch(new URL('api/archive', baseUrl));
      check(refused.status === 401, `the API refuses a request without a token (${refused.status})`);
      await waitView(page, `!document.querySelector('[data-testid="login"]').hidden`,
        'the page asks for a token');
      check(true, 'the page asks for a token');
      await page.fill('[data-testid="token"]', token);
      await page.click('[data-testid="login-submit"]');
      await waitView(page, `document.querySelectorAll('[data-testid="motion-row"]').length === ` +
        `${listing.motions.length}`, 'after signing in the archive list loads');
      pageErrors.splice(errorsAtStart);
      await page.reload({ waitUntil: 'load' });
      await waitView(page, `document.querySelectorAll('[data-testid="motion-row"]').length === ` +
        `${listing.motions.length}`, 'a reload of the tab keeps the token');
      const stillHidden = await page.$eval('[data-testid="login"]', (el) => el.hidden);
      check(stillHidden, 'a reload of the tab keeps the token (no prompt, the list loads)');
    }
    await waitView(page, `document.querySelectorAll('[data-testid="motion-row"]').length === ` +
      `${listing.motions.length}`, `the archive list shows all ${listing.motions.length} motions`);
    check(true, `the archive list shows all ${listing.motions.length} motions`);
    const filterKeys = Object.keys(archive.labels || {});
    const selects = await page.$$eval('[data-testid^="filter-"]', (els) => els.length);
    check(selects === filterKeys.length, `one label dropdown per key (${filterKeys.join(', ')})`);

    // A label filter narrows the list (and is quoted safely).
    await page.selectOption('[data-testid="filter-content"]', 'walk');
    const walks = listing.motions.filter((m) => m.labels.content === 'walk').length;
    await waitView(page, `document.querySelectorAll('[data-testid="motion-row"]').length === ${walks}`,
      `the content=walk dropdown lists the ${walks} walks`);
    check(true, `the content=walk dropdown lists the ${walks} walks`);
    await page.selectOption('[data-testid="filter-content"]', '');
    await waitView(page, `document.querySelectorAll('[data-testid="motion-row"]').length === ` +
      `${listing.motions.length}`, 'clearing the dropdown lists every motion again');

    // A bad SQL filter is reported with the server's message, and the list is kept. The 400
    // and the page's console.error of it are expected here, so they are not counted below.
    const errorsBefore = pageErrors.length;
    await page.fill('[data-testid="where"]', 'no_such_column = 1');
    await page.press('[data-testid="where"]', 'Enter');
    await waitView(page, `document.querySelector('[data-testid="status"]').className === 'error'`,
      'a bad where filter is reported');
    const statusText = await page.textContent('[data-testid="status"]');
    check(statusText.includes('no_such_column'), `a bad where filter is reported: "${statusText}"`);
    pageErrors.splice(errorsBefore);
    await page.fill('[data-testid="where"]', '');
    await page.press('[data-testid="where"]', 'Enter');
    await waitView(page, `document.querySelectorAll('[data-testid="motion-row"]').length === ` +
      `${listing.motions.length}`, 'an empty where box lists every motion again');

    // Whole query: demo_walk_normal_001, A-LTK, k 5.
    const walk = byName.get('demo_walk_normal_001');
    await page.click(`[data-testid="motion-row"][data-name="demo_walk_normal_001"]`);
    await waitView(page, 'window.mocapdbView.queryJoints() > 0', 'the query player shows the walk');
    await page.selectOption('[data-testid="measure"]', 'altk');
    await page.fill('[data-testid="k"]', '5');
    const [sent, rows] = await runFromPage(page, 5);
    check(sent.query?.id === walk.id && sent.measure === 'altk' && sent.k === 5 && !sent.partial,
      `the page sent ${JSON.stringify(sent)}`);
    check(rows.slice(0, 3).every((r) => r.cells[2].includes('content=walk')),
      `the first results are walks (${rows.slice(0, 3).map((r) => r.name).join(', ')})`);
    check(rows.every((r, i) => i === 0 || r.score <= rows[i - 1].score),
      `the scores descend (${rows.map((r) => r.score.toFixed(4)).join(' ≥ ')})`);
    sameRows(rows, await api('POST', 'api/query', sent), 'whole query');

    await chooseFirstResult(page, 'whole query');
    await checkPlayers(page, 'whole query');
    await checkSync(page, 'whole query');
    const segment = await view(page, 'segment');
    const matchFrames = byName.get(rows[0].name).frames;
    check(Array.isArray(segment) && segment[0] === 0 && segment[1] === matchFrames - 1,
      `the match timeline marks the whole match as matched (${segment?.join('–')} of ` +
      `${matchFrames} frames)`);

    // The README's screenshot: the walk query with its best match playing.
    if (screenshotPath) {
      await page.evaluate(() => window.mocapdbView.seek(Math.floor(window.mocapdbView.pathLength() * 0.4)));
      await page.click('[data-testid="play"]');
      await page.waitForTimeout(400);
      await view(page, 'pause');
      await page.screenshot({ path: screenshotPath });
      check(true, `screenshot saved to ${screenshotPath}`);
    }

    // Partial query: frames 20:49 of a wave, DTW, k 3.
    await page.click(`[data-testid="motion-row"][data-name="demo_wave_big_001"]`);
    await waitView(page, `document.querySelector('[data-testid="query-name"]').textContent === ` +
      `'demo_wave_big_001'`, 'the wave becomes the query');
    await page.selectOption('[data-testid="measure"]', 'dtw');
    await page.fill('[data-testid="k"]', '3');
    await page.fill('[data-testid="frames"]', '20:49');
    await page.check('[data-testid="partial"]');
    const [sentPartial, partialRows] = await runFromPage(page, 3);
    check(sentPartial.partial === true && sentPartial.frames === '20:49' &&
      sentPartial.measure === 'dtw', `the page sent ${JSON.stringify(sentPartial)}`);
    const partialReply = await api('POST', 'api/query', sentPartial);
    sameRows(partialRows, partialReply, 'partial query');
    check(partialRows.every((r, i) => r.cells[4] ===
      `${partialReply.results[i].start_frame}–${partialReply.results[i].end_frame}`),
      `every row shows its segment (${partialRows.map((r) => r.cells[4]).join(', ')})`);
    check(partialRows[0].cells[2].includes('content=wave'),
      `the best partial match is a wave (${partialRows[0].name})`);
    await chooseFirstResult(page, 'partial query');
    const first = partialReply.results[0];
    const partialSegment = await view(page, 'segment');
    check(partialSegment && partialSegment[0] === first.start_frame &&
      partialSegment[1] === first.end_frame,
      `the match timeline marks the matched segment ${partialSegment?.join('–')}`);
    await checkPlayers(page, 'partial query');
    await checkSync(page, 'partial query');
    const partialPoint = await view(page, 'pathPoint');
    check(partialPoint[0] >= 20 && partialPoint[0] <= 49,
      `the query plays inside its frames 20:49 (frame ${partialPoint[0]})`);

    // Upload: a demo BVH file becomes the query.
    await page.uncheck('[data-testid="partial"]');
    await page.fill('[data-testid="frames"]', '');
    await page.selectOption('[data-testid="measure"]', 'altk');
    await page.fill('[data-testid="k"]', '5');
    const [uploadReply] = await Promise.all([
      page.waitForResponse((r) => r.url().includes('/api/uploads') && r.request().method() === 'POST',
        { timeout: kTimeoutMs }),
      page.setInputFiles('[data-testid="upload"]', uploadFile),
    ]);
    check(uploadReply.ok(), `POST /api/uploads answered ${uploadReply.status()}`);
    await waitView(page, `document.querySelector('[data-testid="query-name"]').textContent ` +
      `.includes('demo_squat_fast_002') && window.mocapdbView.queryJoints() > 0`,
      'the uploaded clip becomes the query and plays');
    const [sentUpload, uploadRows] = await runFromPage(page, 5);
    check(typeof sentUpload.query?.upload === 'string',
      `the page queried with the upload (${JSON.stringify(sentUpload.query)})`);
    sameRows(uploadRows, await api('POST', 'api/query', sentUpload), 'upload query');
    check(uploadRows[0].cells[2].includes('content=squat'),
      `the best match of the uploaded squat is a squat (${uploadRows[0].name}, ` +
      `score ${uploadRows[0].score.toFixed(4)})`);
    await chooseFirstResult(page, 'upload query');
    await checkPlayers(page, 'upload query');

    if (readUrl && writeUrl && writeToken) {
      await checkSuggestions(context, readUrl, false, pageErrors);
      await checkSuggestions(context, writeUrl, true, pageErrors);
    }

    check(pageErrors.length === 0, `no errors in the page${pageErrors.length ? ': ' +
      pageErrors.join(' | ') : ''}`);
  } catch (err) {
    if (screenshotPath && context.pages()[0]) {
      const failed = screenshotPath.replace(/(\.png)?$/, '-failed.png');
      await context.pages()[0].screenshot({ path: failed }).catch(() => {});
      console.error(`e2e: the page at the failure is in ${failed}`);
    }
    if (pageErrors.length) console.error(`e2e: page errors: ${pageErrors.join(' | ')}`);
    throw err;
  } finally {
    await context.close();
    rmSync(profile, { recursive: true, force: true });
  }
}

main().then(
  () => {
    console.log(`e2e: all ${checks} checks passed in ${((Date.now() - started) / 1000).toFixed(1)} s`);
  },
  (err) => {
    console.error(`e2e: FAIL: ${err instanceof CheckFailed ? err.message : err.stack || err}`);
    process.exit(1);
  },
);
