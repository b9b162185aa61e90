// The viewer in a real browser (Debian's chromium, headless, driven by playwright-core): the
// one-box system is launched on a random ROS domain with the viewer on a free port; the page
// must load, show the camera (AR) view and the 3-D surface live, and a click on the camera
// view must start a scan that the executive takes (its status names the new region), after
// which the mosaic and the fused cloud arrive. Screenshots go to --artifacts.
//   node viewer_test.mjs --exe build/bin/endoscan --source . --artifacts build/test-artifacts
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';

const args = Object.fromEntries(process.argv.slice(2).reduce((pairs, a, i, all) =>
  (a.startsWith('--') ? [...pairs, [a.slice(2), all[i + 1]]] : pairs), []));
const source = path.resolve(args.source ?? '.');
const exe = path.resolve(args.exe ?? 'build/bin/endoscan');
const artifacts = path.resolve(args.artifacts ?? 'build/test-artifacts');
const require = createRequire(path.join(source, 'web', 'package.json'));
const { chromium } = require('playwright-core');

function fail(message) {
  console.error(`FAIL: ${message}`);
  process.exitCode = 1;
  throw new Error(message);
}

function freePort() {
  return new Promise((resolve) => {
    const server = net.createServer();
    server.listen(0, '127.0.0.1', () => { const { port } = server.address(); server.close(() => resolve(port)); });
  });
}

async function until(what, condition, timeoutS) {
  const end = Date.now() + timeoutS * 1000;
  while (Date.now() < end) {
    if (await condition()) return;
    await new Promise((r) => setTimeout(r, 250));
  }
  fail(`${what} within ${timeoutS} s`);
}

// The one-box launch with absolute config paths, the viewer on `port`, outputs in `dir`.
function writeLaunch(dir, port) {
  let text = fs.readFileSync(path.join(source, 'bringup', 'sim_one_box.yaml'), 'utf8');
  text = text.replaceAll('../config', path.join(source, 'config'));
  text = text.replaceAll('save_dir: out/mosaics', `save_dir: ${path.join(dir, 'mosaics')}`);
  text = text.replaceAll('export_dir: out/fusion', `export_dir: ${path.join(dir, 'fusion')}`);
  text = text.replace(/(component: viewer\n\s+params: [^\n#]+)/, `$1\n        parameters: {port: ${port}}`);
  const file = path.join(dir, 'launch.yaml');
  fs.writeFileSync(file, text);
  return file;
}

const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'endoscan_viewer_browser_'));
const port = await freePort();
const domain = 1 + Math.floor(Math.random() * 200);
const log = fs.openSync(path.join(dir, 'launch.log'), 'w');
const launch = spawn(exe, ['launch', writeLaunch(dir, port)], {
  env: { ...process.env, ROS_DOMAIN_ID: String(domain) }, stdio: ['ignore', log, log], detached: true });
let browser = null;
try {
  const url = `http://127.0.0.1:${port}/`;
  await until('the page served', async () => (await fetch(url).catch(() => null))?.ok, 60);
  browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true,
                                    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
  const page = await browser.newPage({ viewport: { width: 1400, height: 1100 } });
  page.on('pageerror', (e) => console.error(`page error: ${e.message}`));
  await page.goto(url);
  const state = () => page.evaluate(() => window.viewerState);
  await until('the WebSocket live', async () => (await state()).connected, 20);
  if (!(await state()).webgl) fail('no WebGL in headless chromium (the 3-D view needs it)');
  await until('camera (AR) frames painted', async () => (await state()).frames.camera >= 5, 60);
  await until('the surface in the 3-D view', async () => (await state()).points.surface > 1000, 90);
  fs.mkdirSync(artifacts, { recursive: true });
  await page.screenshot({ path: path.join(artifacts, 'viewer_before_click.png') });
  // Click where `endoscan scan --target-px 330,230` aims (the main run's first region).
  const box = await page.locator('#camera').boundingBox();
  const size = await page.evaluate(() => [document.getElementById('camera').width, document.getElementById('camera').height]);
  await page.mouse.click(box.x + 330 * box.width / size[0], box.y + 230 * box.height / size[1]);
  await until('the request acknowledged', async () => (await state()).notices.some((n) => n.includes('requested')), 10);
  await until('the executive scanning the clicked region', async () => {
    const s = (await state()).status;
    return s && s.region_id === 'view1' && ['GLOBAL', 'LOCAL'].includes(s.state);
  }, 60);
  await until('mosaic frames painted', async () => (await state()).frames.mosaic >= 2, 120);
  await until('the fused mosaic in the 3-D view', async () => (await state()).points.fusion > 100, 120);
  await page.screenshot({ path: path.join(artifacts, 'viewer.png') });
  const delays = (await state()).paintDelayMs.slice().sort((a, b) => a - b);
  const q = (p) => delays[Math.min(delays.length - 1, Math.floor(p * delays.length))];
  console.log(`[viewer] pCLE frame to paint in the browser over ${delays.length} camera frames: ` +
              `p50 ${q(0.5).toFixed(0)} ms, p99 ${q(0.99).toFixed(0)} ms`);
  console.log(`PASS: page live, click started region view1; screenshots in ${artifacts}`);
} catch (e) {
  console.error(`launch log: ${path.join(dir, 'launch.log')}`);
  process.exitCode = 1;
  if (!String(e.message).startsWith('FAIL') && !String(e).includes('within')) console.error(e);
} finally {
  if (browser) await browser.close();
  try { process.kill(-launch.pid, 'SIGINT'); } catch { /* already gone */ }
  await new Promise((r) => { const t = setTimeout(() => { try { process.kill(-launch.pid, 'SIGKILL'); } catch {} r(); }, 20000);
                              launch.on('exit', () => { clearTimeout(t); r(); }); });
  if (process.exitCode !== 1) fs.rmSync(dir, { recursive: true, force: true });
}
