// The viewer in a real browser (Debian's chromium, headless, driven by playwright-core): the
// one-box system is launched on a random ROS domain with the viewer on a free port; the page
// must load, show the camera (AR) view and the 3-D surface live, and a click on the camera
// view must start a scan that the executive takes (its status names the new region), after
// which the mosaic and the fused cloud arrive. Screenshots go to --artifacts.
//   node viewer_test.mjs --exe build/bin/endoscan --source . --artifacts build/test-artifacts
import fs from 'node:fs';
import path from 'node:path';
import { fail, launchChromium, openViewer, parseArgs, quantile, startOneBox, until } from './one_box_viewer.mjs';

const args = parseArgs(process.argv.slice(2));
const source = path.resolve(args.source ?? '.');
const exe = path.resolve(args.exe ?? 'build/bin/endoscan');
const artifacts = path.resolve(args.artifacts ?? 'build/test-artifacts');

const system = await startOneBox({ exe, source });
let browser = null;
try {
  browser = await launchChromium(source);
  const { page, state } = await openViewer(browser, system.url);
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
  const delays = (await state()).paintDelayMs;
  console.log(`[viewer] pCLE frame to paint in the browser over ${delays.length} camera frames: ` +
              `p50 ${quantile(delays, 0.5).toFixed(0)} ms, p99 ${quantile(delays, 0.99).toFixed(0)} ms`);
  console.log(`PASS: page live, click started region view1; screenshots in ${artifacts}`);
} catch (e) {
  console.error(`launch log: ${path.join(system.dir, 'launch.log')}`);
  process.exitCode = 1;
  if (!String(e.message).startsWith('FAIL') && !String(e).includes('within')) console.error(e);
} finally {
  if (browser) await browser.close();
  await system.stop(process.exitCode === 1);
}
