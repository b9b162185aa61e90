// The one-box system with the viewer, launched for a browser to look at: shared by the browser
// test (viewer_test.mjs) and the paint-delay benchmark (tools/bench/viewer_paint_delay.mjs).
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';

/** `--key value` pairs of the command line. */
export function parseArgs(argv) {
  return Object.fromEntries(argv.reduce((pairs, a, i, all) =>
    (a.startsWith('--') ? [...pairs, [a.slice(2), all[i + 1]]] : pairs), []));
}

export function fail(message) {
  console.error(`FAIL: ${message}`);
  process.exitCode = 1;
  throw new Error(message);
}

export function freePort() {
  return new Promise((resolve) => {
    const server = net.createServer();
    server.listen(0, '127.0.0.1', () => { const { port } = server.address(); server.close(() => resolve(port)); });
  });
}

export async function until(what, condition, timeoutS) {
  const end = Date.now() + timeoutS * 1000;
  while (Date.now() < end) {
    if (await condition()) return;
    await new Promise((r) => setTimeout(r, 250));
  }
  fail(`${what} within ${timeoutS} s`);
}

// The one-box launch with absolute config paths, the viewer on `port`, outputs in `dir`.
function writeLaunch(source, dir, port) {
  let text = fs.readFileSync(path.join(source, 'bringup', 'sim_one_box.yaml'), 'utf8');
  text = text.replaceAll('../config', path.join(source, 'config'));
  text = text.replaceAll('save_dir: out/mosaics', `save_dir: ${path.join(dir, 'mosaics')}`);
  text = text.replaceAll('export_dir: out/fusion', `export_dir: ${path.join(dir, 'fusion')}`);
  text = text.replace(/(component: viewer\n\s+params: [^\n#]+)/, `$1\n        parameters: {port: ${port}}`);
  const file = path.join(dir, 'launch.yaml');
  fs.writeFileSync(file, text);
  return file;
}

/**
 * Launches the one-box system on a random ROS domain with the viewer on a free port. Returns
 * { url, dir, domain, exe, stop() }; stop() ends the launch (SIGINT, then SIGKILL after 20 s)
 * and removes `dir` unless `keepDir`.
 */
export async function startOneBox({ exe, source }) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'endoscan_viewer_browser_'));
  const port = await freePort();
  const domain = 1 + Math.floor(Math.random() * 200);
  const log = fs.openSync(path.join(dir, 'launch.log'), 'w');
  const launch = spawn(exe, ['launch', writeLaunch(source, dir, port)], {
    env: { ...process.env, ROS_DOMAIN_ID: String(domain) }, stdio: ['ignore', log, log], detached: true });
  const stop = async (keepDir) => {
    try { process.kill(-launch.pid, 'SIGINT'); } catch { /* already gone */ }
    await new Promise((r) => { const t = setTimeout(() => { try { process.kill(-launch.pid, 'SIGKILL'); } catch {} r(); }, 20000);
                                launch.on('exit', () => { clearTimeout(t); r(); }); });
    if (!keepDir) fs.rmSync(dir, { recursive: true, force: true });
  };
  return { url: `http://127.0.0.1:${port}/`, dir, domain, exe, stop };
}

/**
 * Debian's chromium, headless, with software WebGL, through playwright-core from web/. With
 * `nice`, chromium runs at the lowest CPU priority: on one machine its software WebGL
 * otherwise takes the cores the pipeline needs, which says nothing about the server.
 */
export async function launchChromium(source, { nice = false } = {}) {
  const require = createRequire(path.join(source, 'web', 'package.json'));
  const { chromium } = require('playwright-core');
  let executablePath = '/usr/bin/chromium';
  if (nice) {
    executablePath = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'endoscan_chromium_')), 'chromium');
    fs.writeFileSync(executablePath, '#!/bin/sh\nexec nice -n 19 /usr/bin/chromium "$@"\n', { mode: 0o755 });
  }
  return chromium.launch({ executablePath, headless: true,
                           args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
}

/** Opens the viewer in a new page and waits for its WebSocket; returns { page, state() }. */
export async function openViewer(browser, url) {
  await until('the page served', async () => (await fetch(url).catch(() => null))?.ok, 60);
  const page = await browser.newPage({ viewport: { width: 1400, height: 1100 } });
  page.on('pageerror', (e) => console.error(`page error: ${e.message}`));
  await page.goto(url);
  const state = () => page.evaluate(() => window.viewerState);
  await until('the WebSocket live', async () => (await state()).connected, 20);
  return { page, state };
}

/** The p-quantile (0..1) of `values`, nearest rank. */
export function quantile(values, p) {
  const sorted = values.slice().sort((a, b) => a - b);
  return sorted[Math.min(sorted.length - 1, Math.floor(p * sorted.length))];
}
