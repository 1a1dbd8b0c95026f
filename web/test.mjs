// The browser test of the web build (`node web/test.mjs`, after `web/build.sh`): serves web/dist/
// on 127.0.0.1, opens it in headless Chromium on software WebGL2 and checks that the app runs,
// that the picture holds water inside the maze, walls and the panel, that N regenerates the maze
// with the water count exact, that a drag moves the water and that the console stays clean; then
// that a share code in the URL opens the native walls on a phone's screen, where a tap toggles a
// wall and Ctrl+Z undoes it; then that the first level, opened from `#level-1`, is won by a click
// and Space, and that its replay verifies natively with `mazeflow replay`. It prints the load
// time and the frame rate it saw; any failed check exits 1 with the reason.
//
// The app reports itself in <html data-mazeflow='{"frame":…}'> (src/web.rs).

import { chromium } from 'playwright-core';
import { execFileSync } from 'node:child_process';
import { existsSync, statSync } from 'node:fs';
import { createServer } from 'node:http';
import { readFile, writeFile } from 'node:fs/promises';
import { extname, join, normalize } from 'node:path';
import { fileURLToPath } from 'node:url';

const dist = fileURLToPath(new URL('./dist/', import.meta.url));
const chromiumPath = process.env.CHROMIUM ?? '/usr/bin/chromium';
// The native binary the browser's run is compared with: MAZEFLOW_BIN, else the newer of the
// release and the debug build in cargo's target dir (wherever CARGO_TARGET_DIR or cargo's
// configuration puts it, as `cargo metadata` says), which `cargo run` and `cargo test` built.
const repo = fileURLToPath(new URL('..', import.meta.url));
function cargoTargetDir() {
  try {
    const meta = execFileSync('cargo', ['metadata', '--format-version', '1', '--no-deps'], { cwd: repo, encoding: 'utf8' });
    return JSON.parse(meta).target_directory;
  } catch {
    return join(repo, 'target');
  }
}
const targetDir = cargoTargetDir();
const nativeBin =
  process.env.MAZEFLOW_BIN ??
  [join(targetDir, 'release/mazeflow'), join(targetDir, 'debug/mazeflow')]
    .filter(existsSync)
    .sort((a, b) => statSync(b).mtimeMs - statSync(a).mtimeMs)[0];
// Loading and compiling the module on two software cores takes a while; so does the first frame.
const START_LIMIT_MS = Number(process.env.START_LIMIT_S ?? 240) * 1000;
// The demo's wall colour in sRGB bytes (`view::WALL_COLOR`) and the panel's width (`ui::PANEL_WIDTH`).
const WALL = [204, 191, 168];
const PANEL = 300;
const [WIDTH, HEIGHT] = [1280, 800];

// Where to keep the screenshots the test judges (WEB_TEST_SHOTS=DIR), for a person to look at.
const shots = process.env.WEB_TEST_SHOTS;

async function shoot(page, name) {
  const png = await page.screenshot();
  if (shots) await writeFile(join(shots, `${name}.png`), png);
  return png;
}

const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm' };

// Everything the page logged, shown when a check fails.
const log = [];

function fail(why) {
  console.error(`web test: FAIL: ${why}`);
  if (log.length > 0) console.error(`the page's last messages:\n${log.slice(-30).join('\n')}`);
  process.exit(1);
}

function serve() {
  const server = createServer(async (req, res) => {
    const path = normalize(decodeURIComponent(new URL(req.url, 'http://x').pathname)).replace(/^(\.\.[/\\])+/, '');
    const file = join(dist, path.endsWith('/') ? `${path}index.html` : path);
    try {
      const body = await readFile(file);
      res.writeHead(200, { 'content-type': TYPES[extname(file)] ?? 'application/octet-stream' });
      res.end(body);
    } catch {
      res.writeHead(404).end();
    }
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function status(page) {
  const text = await page.evaluate(() => document.documentElement.dataset.mazeflow ?? null);
  return text ? JSON.parse(text) : null;
}

async function waitFor(page, what, limitMs, pred) {
  const start = Date.now();
  for (;;) {
    const s = await status(page);
    if (s && pred(s)) return s;
    if (Date.now() - start > limitMs) fail(`${what} within ${limitMs / 1000} s (last status ${JSON.stringify(s)})`);
    await sleep(250);
  }
}

function exact(s) {
  return s.live + s.drained + s.erased + s.recycled === s.emitted;
}

// Counts the screenshot's pixels in a blank page of the same browser: no PNG decoder needed.
async function pixels(browser, png) {
  const page = await browser.newPage();
  const result = await page.evaluate(
    async ({ b64, WALL, PANEL }) => {
      const img = new Image();
      img.src = `data:image/png;base64,${b64}`;
      await img.decode();
      const c = document.createElement('canvas');
      [c.width, c.height] = [img.width, img.height];
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data;
      const isWall = (r, gr, b) => Math.abs(r - WALL[0]) <= 12 && Math.abs(gr - WALL[1]) <= 12 && Math.abs(b - WALL[2]) <= 12;
      const isWater = (r, gr, b) => b > 100 && b > r + 50;
      const isPanel = (r, gr, b) => r === gr && gr === b && r >= 40 && r <= 220;
      let panel = 0;
      const walls = [];
      const water = [];
      for (let y = 0; y < c.height; y++) {
        for (let x = 0; x < c.width; x++) {
          const i = 4 * (y * c.width + x);
          const [r, gr, b] = [d[i], d[i + 1], d[i + 2]];
          if (x < PANEL - 3) panel += isPanel(r, gr, b) ? 1 : 0;
          else if (isWall(r, gr, b)) walls.push([x, y]);
          else if (isWater(r, gr, b)) water.push([x, y]);
        }
      }
      return { width: c.width, height: c.height, panel, walls, water };
    },
    { b64: png.toString('base64'), WALL, PANEL },
  );
  await page.close();
  return result;
}

function checkPicture(p) {
  if (p.width !== WIDTH || p.height !== HEIGHT) fail(`screenshot is ${p.width}x${p.height}`);
  const panelShare = p.panel / (PANEL * p.height);
  if (panelShare <= 0.05) fail(`the panel's widgets cover ${(100 * panelShare).toFixed(1)} % of the left strip`);
  if (p.walls.length <= 20_000) fail(`wall pixels: ${p.walls.length}`);
  if (p.water.length <= 2_000) fail(`water pixels: ${p.water.length}`);
  const xs = p.walls.map((q) => q[0]);
  const ys = p.walls.map((q) => q[1]);
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  if (x0 <= PANEL) fail(`the maze starts at x = ${x0}, under the panel`);
  const inside = p.water.filter(([x, y]) => x >= x0 && x <= x1 && y >= y0 && y <= y1);
  const share = inside.length / p.water.length;
  // Only the pour above the entry and the drain below the exit lie outside the frame.
  if (share <= 0.7) fail(`water inside the maze: ${(100 * share).toFixed(0)} %`);
  if (p.water.some(([x]) => x < x0 || x > x1)) fail('water left or right of the maze');
  console.log(
    `web test: picture: ${p.walls.length} wall, ${p.water.length} water pixels ` +
      `(${(100 * share).toFixed(0)} % inside the maze), panel ${(100 * panelShare).toFixed(1)} %`,
  );
  // The row holding the most water: the drag goes along it.
  const rows = new Map();
  for (const [, y] of inside) rows.set(y, (rows.get(y) ?? 0) + 1);
  const row = [...rows.entries()].reduce((a, b) => (b[1] > a[1] ? b : a))[0];
  return { maze: [x0, x1, y0, y1], row };
}

// Keeps what a page logs; its errors fail the test at the end.
function watch(page) {
  page.on('console', (m) => {
    log.push(`${m.type()}: ${m.text()}`);
    // Bevy logs through console.log, its errors marked ERROR; a Rust panic names itself.
    if (m.type() === 'error' || /\bERROR\b|panicked/.test(m.text())) errors.push(m.text());
  });
  page.on('pageerror', (e) => {
    log.push(`exception: ${e}`);
    errors.push(String(e));
  });
}

function native(args) {
  if (!nativeBin) fail(`no native mazeflow binary under ${targetDir} to compare with (set MAZEFLOW_BIN)`);
  return JSON.parse(execFileSync(nativeBin, args, { encoding: 'utf8' }));
}

// A share code in the URL opens that maze, the same walls as natively, on a phone's screen with
// touch: the panel starts collapsed, the maze fits, a tap with the toggle tool toggles a wall and
// Ctrl+Z takes it back, the URL following each change.
async function sharedMazeOnAPhone() {
  const code = 'mf1-gAu5OLrH';
  const context = await browser.newContext({ viewport: { width: 390, height: 844 }, hasTouch: true, isMobile: true });
  const page = await context.newPage();
  watch(page);
  await page.goto(`${url}#${code}`);
  const opened = await waitFor(page, 'the shared maze', START_LIMIT_MS, (s) => s.frame > 5 && s.probe !== null);
  const want = native(['maze', '--code', code, '--format', 'json']).walls_fingerprint;
  if (opened.walls_fingerprint !== want) fail(`#${code} opened walls ${opened.walls_fingerprint}, natively ${want}`);
  const [px, py, standing] = opened.probe;
  if (!(px > 0 && px < 390 && py > 0 && py < 844)) fail(`the probed wall is at ${px}, ${py}: off the phone's screen`);
  const png = await page.screenshot();
  if (shots) await writeFile(join(shots, 'phone.png'), png);
  await page.focus('#mazeflow');
  await page.keyboard.press('4');
  await waitFor(page, 'the toggle tool', 10_000, (s) => s.tool === 'toggle wall');
  await page.touchscreen.tap(px, py);
  const tapped = await waitFor(page, 'a tap toggling the wall', 20_000, (s) => s.probe && s.probe[2] !== standing);
  if (tapped.undo !== opened.undo + 1) fail(`after the tap undo holds ${tapped.undo} steps`);
  if (tapped.walls_fingerprint === want) fail('the tap left the walls as they were');
  const hash = await page.evaluate(() => location.hash);
  if (hash === `#${code}` || !hash.startsWith('#mf1-')) fail(`after the tap the URL says ${hash}`);
  const edited = native(['maze', '--code', hash.slice(1), '--format', 'json']).walls_fingerprint;
  if (edited !== tapped.walls_fingerprint) fail(`the URL's code ${hash} has walls ${edited}, the page ${tapped.walls_fingerprint}`);
  await page.keyboard.press('Control+z');
  const undone = await waitFor(page, 'Ctrl+Z undoing the tap', 20_000, (s) => s.probe && s.probe[2] === standing);
  if (undone.walls_fingerprint !== want) fail(`after the undo the walls are ${undone.walls_fingerprint}, not ${want}`);
  if (!exact(undone)) fail(`count after the undo: ${JSON.stringify(undone)}`);
  console.log(`web test: phone: #${code} opened the native walls ${want}; a tap toggled a wall (URL ${hash}), Ctrl+Z undid it`);
  await context.close();
}

// The first level from its link, played as a newcomer would: a click on the wall in the water's
// way, Space to start the water, the win screen; the replay the page recorded verifies natively
// to the same result, bit for bit.
async function firstLevelWon() {
  const page = await browser.newPage({ viewport: { width: WIDTH, height: HEIGHT } });
  watch(page);
  await page.goto(`${url}#level-1`);
  const ready = await waitFor(page, 'level 1', START_LIMIT_MS, (s) => s.frame > 5 && s.level && s.level.solution_probe);
  if (!ready.level.paused || ready.level.outcome !== 'playing') fail(`level 1 opened as ${JSON.stringify(ready.level)}`);
  const [x, y] = ready.level.solution_probe;
  await page.mouse.click(x, y);
  await waitFor(page, 'the click toggling the wall', 20_000, (s) => s.undo === 1);
  await page.focus('#mazeflow');
  await page.keyboard.press('Space');
  const won = await waitFor(page, 'the win screen', 120_000, (s) => s.level && s.level.outcome !== 'playing' && s.level.replay);
  await shoot(page, 'won');
  if (won.level.outcome !== 'won') fail(`level 1 ended ${JSON.stringify(won.level)}`);
  const replayed = native(['replay', won.level.replay]);
  for (const key of ['won', 'seconds', 'stars', 'edits', 'water_used', 'fingerprint']) {
    if (replayed[key] !== won.level.result[key]) {
      fail(`the replay's ${key} is ${replayed[key]} natively, ${won.level.result[key]} in the browser`);
    }
  }
  console.log(
    `web test: level 1 won in ${won.level.result.seconds.toFixed(2)} s with ${won.level.result.stars} stars; ` +
      `its replay verifies natively (${replayed.fingerprint})`,
  );
  await page.close();
}

const server = await serve();
const url = `http://127.0.0.1:${server.address().port}/`;
const browser = await chromium.launch({
  executablePath: chromiumPath,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const errors = [];
try {
  const page = await browser.newPage({ viewport: { width: WIDTH, height: HEIGHT } });
  watch(page);

  const t0 = Date.now();
  await page.goto(url);
  await waitFor(page, 'the app reports a frame', START_LIMIT_MS, (s) => s.frame > 0);
  const firstFrame = (Date.now() - t0) / 1000;
  await waitFor(page, 'water moving', START_LIMIT_MS, (s) => s.live > 0 && s.mean_speed > 0.05);
  const moving = (Date.now() - t0) / 1000;
  console.log(`web test: first frame after ${firstFrame.toFixed(1)} s, moving water after ${moving.toFixed(1)} s`);

  // The frame rate and the simulation's share of a frame, over ten seconds.
  const a = await status(page);
  const ta = Date.now();
  await sleep(10_000);
  const b = await status(page);
  const frames = b.frame - a.frame;
  const fps = frames / ((Date.now() - ta) / 1000);
  const simMs = (1000 * (b.sim_seconds - a.sim_seconds)) / Math.max(frames, 1);
  console.log(
    `web test: ${fps.toFixed(1)} frames/s, simulation ${simMs.toFixed(2)} ms/frame, ${b.live} particles ` +
      `(simulated ${(b.sim_time - a.sim_time).toFixed(2)} s in 10 s)`,
  );

  // Water must have reached into the maze before the picture is judged.
  await waitFor(page, 'the water filling the maze', START_LIMIT_MS, (s) => s.sim_time >= 6 && s.live >= 300);
  const picture = checkPicture(await pixels(browser, await shoot(page, 'water')));

  // The browser's one thread against the native run of the same scene, bit for bit: the page
  // reports the particles' fingerprint after a fixed step before anything was touched.
  const checked = await waitFor(page, 'the fingerprint', START_LIMIT_MS, (s) => s.check !== null);
  if (!nativeBin) fail(`no native mazeflow binary under ${targetDir} to compare with (set MAZEFLOW_BIN)`);
  const native = JSON.parse(
    execFileSync(nativeBin, ['headless', '--seconds', String(checked.check_step / 60), '--single-thread', '--json']),
  );
  if (native.steps !== checked.check_step) fail(`the native run took ${native.steps} steps, not ${checked.check_step}`);
  if (native.fingerprint !== checked.check) {
    fail(`after ${checked.check_step} steps the browser's particles are ${checked.check}, the native ones ${native.fingerprint}`);
  }
  console.log(`web test: after ${native.steps} steps the browser and the native run agree bit for bit (${native.fingerprint})`);

  // A drag pushes the water its way: the particles' mean horizontal velocity while dragging right
  // against while dragging left, so the flow's own drift cancels. How much of the water one row's
  // drag reaches depends on where the flow is then: differences of 0.08-0.21 m/s were seen.
  const [x0, x1] = [picture.maze[0], picture.maze[1]];
  const y = picture.row;
  async function drag(from, to) {
    let [lo, hi] = [Infinity, -Infinity];
    for (let pass = 0; pass < 3; pass++) {
      await page.mouse.move(from, y);
      await page.mouse.down();
      for (let k = 1; k <= 10; k++) {
        await page.mouse.move(from + ((to - from) * k) / 10, y, { steps: 2 });
        await sleep(40);
        const vx = (await status(page)).mean_vx;
        [lo, hi] = [Math.min(lo, vx), Math.max(hi, vx)];
      }
      await page.mouse.up();
    }
    return [lo, hi];
  }
  const [, right] = await drag(x0 + 10, x1 - 10);
  await sleep(500);
  const [left] = await drag(x1 - 10, x0 + 10);
  if (!(right > left + 0.05)) {
    fail(`dragging right reached a mean x velocity of ${right.toFixed(3)} m/s, dragging left ${left.toFixed(3)}`);
  }
  console.log(`web test: drag: mean x velocity up to ${right.toFixed(3)} m/s dragging right, down to ${left.toFixed(3)} dragging left`);
  const dragged = await status(page);
  if (!exact(dragged)) fail(`count after the drags: ${JSON.stringify(dragged)}`);

  // N: a new seed, a rebuilt maze, and not one particle lost or made.
  const before = await status(page);
  if (!exact(before)) fail(`count before N: ${JSON.stringify(before)}`);
  await page.focus('#mazeflow');
  await page.keyboard.press('n');
  const after = await waitFor(page, 'N regenerating the maze', 30_000, (s) => s.rebuilds > before.rebuilds);
  if (after.seed === before.seed) fail(`N kept the seed ${before.seed}`);
  if (!exact(after)) fail(`count after N: ${JSON.stringify(after)}`);
  console.log(`web test: N: seed ${before.seed} -> ${after.seed}, ${after.live} live = ${after.emitted} emitted - ${after.drained} drained - ${after.erased} erased - ${after.recycled} recycled`);

  // V: the debug view's dots, drawn from a float texture (WebGL2 has no storage buffers).
  await page.focus('#mazeflow');
  await page.keyboard.press('v');
  await waitFor(page, 'V switching to the speed view', 10_000, (s) => s.view === 'speed');
  await sleep(2_000);
  const dots = await pixels(browser, await shoot(page, 'debug'));
  if (dots.water.length <= 2_000) fail(`the debug view shows ${dots.water.length} dot pixels`);
  console.log(`web test: debug view: ${dots.water.length} dot pixels`);

  const last = await status(page);
  if (!exact(last)) fail(`count at the end: ${JSON.stringify(last)}`);
  await page.close();

  await sharedMazeOnAPhone();
  await firstLevelWon();
} finally {
  await browser.close();
  server.close();
}
if (errors.length > 0) fail(`the console shows errors:\n${errors.join('\n')}`);
console.log('web test: ok');
