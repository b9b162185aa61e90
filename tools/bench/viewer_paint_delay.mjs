// Benchmark: the delay from a pCLE frame's arrival at the viewer to the browser's paint of the
// camera view carrying it (p50, p99), for a browser at full speed and, connected at the same
// time, one slowed 4x (Chrome's CPU throttling), during a scan of the one-box system; and the
// mosaicker's /mosaic/shift rate meanwhile, which a slow browser must not lower.
//   node tools/bench/viewer_paint_delay.mjs --exe build/bin/endoscan --source . [--seconds 40]
import { spawn } from 'node:child_process';
import path from 'node:path';
import { launchChromium, openViewer, parseArgs, quantile, startOneBox, until } from '../../tests/viewer/browser/one_box_viewer.mjs';

const args = parseArgs(process.argv.slice(2));
const source = path.resolve(args.source ?? '.');
const exe = path.resolve(args.exe ?? 'build/bin/endoscan');
const seconds = Number(args.seconds ?? 40);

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

const system = await startOneBox({ exe, source });
let browser = null;
try {
  browser = await launchChromium(source);
  const fast = await openViewer(browser, system.url);
  const slow = await openViewer(browser, system.url);
  const cdp = await slow.page.context().newCDPSession(slow.page);
  await cdp.send('Emulation.setCPUThrottlingRate', { rate: 4 });
  await until('camera frames painted', async () => (await fast.state()).frames.camera >= 5, 90);
  const scan = endoscan(system, ['scan', '--target-px', '330,230', '--pattern', 'spiral', '--width-mm', '1.0',
                                 '--region', 'bench', '--timeout-s', '300']);
  await until('mosaic frames painted', async () => (await fast.state()).frames.mosaic >= 1, 180);
  for (const view of [fast, slow]) await view.page.evaluate(() => { window.viewerState.paintDelayMs.length = 0; });
  const rate = await endoscan(system, ['topic', 'hz', '/mosaic/shift', '--duration-s', String(seconds)]);
  console.log(`over ${seconds} s of a spiral scan, both browsers connected:`);
  report('browser', (await fast.state()).paintDelayMs);
  report('browser, CPU 4x slower', (await slow.state()).paintDelayMs);
  const lines = rate.output.trim().split('\n').filter((l) => l.includes('average rate'));
  console.log(`/mosaic/shift meanwhile (80 Hz pCLE frames): ${lines.at(-1) ?? rate.output.trim()}`);
  await scan;
} finally {
  if (browser) await browser.close();
  await system.stop(false);
}
