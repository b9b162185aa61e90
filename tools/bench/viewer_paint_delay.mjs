// Benchmark: the delay from a pCLE frame's arrival at the viewer to the browser's paint of the
// camera view carrying it (p50, p99), for a browser at full speed and, connected at the same
// time, one slowed 4x (Chrome's CPU throttling), during a scan of the one-box system; and the
// mosaicker's /mosaic/shift rate in the same scan without a browser and with both, which the
// server's backpressure keeps a slow browser from lowering (on one machine the browsers'
// software WebGL still takes CPU from the pipeline: compare the two rates).
//   node tools/bench/viewer_paint_delay.mjs --exe build/bin/endoscan --source . [--seconds 40] [--nice no]
import { spawn } from 'node:child_process';
import path from 'node:path';
import { launchChromium, openViewer, parseArgs, quantile, startOneBox, until } from '../../tests/viewer/browser/one_box_viewer.mjs';

const args = parseArgs(process.argv.slice(2));
const source = path.resolve(args.source ?? '.');
const exe = path.resolve(args.exe ?? 'build/bin/endoscan');
const seconds = Number(args.seconds ?? 40);
const nice = (args.nice ?? 'yes') !== 'no';  // --nice no: chromium at normal priority

// Runs `endoscan <argv>` on the system's domain; resolves with its output and exit code.
function endoscan(system, argv) {
  return new Promise((resolve) => {
    const child = spawn(exe, argv, { env: { ...process.env, ROS_DOMAIN_ID: String(system.domain), ROS_LOCALHOST_ONLY: '1' } });
    let output = '';
    child.stdout.on('data', (d) => { output += d; });
    child.stderr.on('data', (d) => { output += d; });
    child.on('exit', (code) => resolve({ code, output }));
  });
}

function report(name, delays) {
  console.log(`${name.padEnd(22)} ${String(delays.length).padStart(5)} frames painted   ` +
              `p50 ${quantile(delays, 0.5).toFixed(0).padStart(5)} ms   p99 ${quantile(delays, 0.99).toFixed(0).padStart(6)} ms`);
}

function lastRate(output) {
  const lines = output.trim().split('\n').filter((l) => l.includes('average rate'));
  return lines.at(-1) ?? output.trim();
}

const system = await startOneBox({ exe, source });
let browser = null;
try {
  const scan = endoscan(system, ['scan', '--target-px', '330,230', '--pattern', 'spiral', '--width-mm', '1.5',
                                 '--region', 'bench', '--timeout-s', '400', '--ready-timeout-s', '200']);
  const unwatched = await endoscan(system, ['topic', 'hz', '/mosaic/shift', '--wait-s', '120', '--duration-s', '15']);
  browser = await launchChromium(source, { nice });
  const fast = await openViewer(browser, system.url);
  const slow = await openViewer(browser, system.url);
  const cdp = await slow.page.context().newCDPSession(slow.page);
  await cdp.send('Emulation.setCPUThrottlingRate', { rate: 4 });
  await until('camera frames painted', async () => (await fast.state()).frames.camera >= 3, 90);
  for (const view of [fast, slow]) await view.page.evaluate(() => { window.viewerState.paintDelayMs.length = 0; });
  const watched = await endoscan(system, ['topic', 'hz', '/mosaic/shift', '--duration-s', String(seconds)]);
  console.log(`during a spiral scan; the browsers${nice ? ' (nice 19)' : ''} over ${seconds} s, both connected:`);
  report('browser', (await fast.state()).paintDelayMs);
  report('browser, CPU 4x slower', (await slow.state()).paintDelayMs);
  console.log(`/mosaic/shift (one per 80 Hz pCLE frame), 15 s before any browser: ${lastRate(unwatched.output)}`);
  console.log(`/mosaic/shift, ${seconds} s with both browsers:                  ${lastRate(watched.output)}`);
  await browser.close();
  browser = null;
  await scan;
} finally {
  if (browser) await browser.close();
  await system.stop(false);
}
