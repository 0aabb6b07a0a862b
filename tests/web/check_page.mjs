// The web page in a real browser: serves the folder `cargo xtask web` wrote on 127.0.0.1, opens
// it in headless Chromium (SwiftShader gives it WebGL2 without a GPU) over the DevTools protocol
// and checks that the page loads with nothing in the console's errors, that the app's first
// frame comes, and that the canvas is drawn (a screenshot with the window's many colours, not a
// blank or a loading line).
//
//   npm install --prefix tests/web        (playwright-core only: no browser download)
//   node tests/web/check_page.mjs target/web [screenshot.png]
//
// CHROMIUM names the browser (default /usr/bin/chromium, Debian's `chromium`). Prints one line
// of JSON with what it measured; exits 1 if a check fails.

import { createServer } from "node:http";
import { readFile, writeFile } from "node:fs/promises";
import { extname, join, normalize } from "node:path";
import { inflateSync } from "node:zlib";
import { chromium } from "playwright-core";

const [dir, shot] = process.argv.slice(2);
if (!dir) {
  console.error("usage: node tests/web/check_page.mjs WEB_DIR [SCREENSHOT.png]");
  process.exit(2);
}
/** How long the app may take to draw its first frame before the check gives up [ms]. */
const FIRST_FRAME_TIMEOUT_MS = 60000;
/** How long the page runs after its first frame before the screenshot [ms]. */
const SETTLE_MS = 3000;

const types = {
  ".html": "text/html; charset=utf-8",
  ".js": "text/javascript",
  ".wasm": "application/wasm",
  ".png": "image/png",
};
const server = createServer(async (req, res) => {
  const asked = normalize(decodeURIComponent(new URL(req.url, "http://x").pathname));
  const path = asked === "/" ? "/index.html" : asked;
  try {
    const body = await readFile(join(dir, path));
    res.writeHead(200, { "content-type": types[extname(path)] ?? "application/octet-stream" });
    res.end(body);
  } catch {
    res.writeHead(404);
    res.end();
  }
});
await new Promise((ok) => server.listen(0, "127.0.0.1", ok));
const url = `http://127.0.0.1:${server.address().port}/`;

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  headless: true,
  args: [
    "--headless=new",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--no-sandbox",
    "--disable-gpu-sandbox",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
  ],
});
const failures = [];
const errors = [];
let result = {};
try {
  // The desktop's screenshots are of egui's dark look; the page follows the browser's scheme.
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 }, colorScheme: "dark" });
  page.on("console", (m) => {
    if (m.type() === "error") errors.push(m.text());
  });
  page.on("pageerror", (e) => errors.push(String(e)));
  const opened = Date.now();
  await page.goto(url);
  const canvas = page.locator("#hydrodrive[data-first-frame-ms]");
  await canvas.waitFor({ state: "attached", timeout: FIRST_FRAME_TIMEOUT_MS });
  const firstFrameMs = Number(await canvas.getAttribute("data-first-frame-ms"));
  const waitedMs = Date.now() - opened;
  await page.waitForTimeout(SETTLE_MS);
  const png = await page.screenshot();
  if (shot) await writeFile(shot, png);
  const { colours, notBackground } = pictureOf(png);
  const renderer = await page.evaluate(() => {
    const gl = document.createElement("canvas").getContext("webgl2");
    const info = gl?.getExtension("WEBGL_debug_renderer_info");
    return {
      webgl2: Boolean(gl),
      webgpu: "gpu" in navigator,
      gl_renderer: info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : null,
    };
  });
  const loadingLeft = await page.locator("#loading").count();
  result = {
    first_frame_ms: firstFrameMs,
    first_frame_seen_after_ms: waitedMs,
    colours,
    not_background: Number(notBackground.toFixed(3)),
    loading_line_left: loadingLeft > 0,
    ...renderer,
    console_errors: errors,
  };
  if (errors.length) failures.push(`${errors.length} errors in the console`);
  if (loadingLeft) failures.push("the loading line is still there");
  // The explorer's window has text, plots in several colours and a dark background: thousands
  // of colours over a good part of the picture. A blank canvas has one.
  if (colours < 200 || notBackground < 0.05) failures.push("the canvas looks blank");
} catch (e) {
  failures.push(String(e));
  result.console_errors = errors;
} finally {
  await browser.close();
  server.close();
}
console.log(JSON.stringify({ ...result, failures }));
process.exit(failures.length ? 1 : 0);

/** The distinct colours of an 8-bit RGB(A) PNG, and the share of pixels unlike its top-left one. */
function pictureOf(png) {
  let pos = 8;
  let width = 0;
  let height = 0;
  let channels = 0;
  const idat = [];
  while (pos < png.length) {
    const len = png.readUInt32BE(pos);
    const type = png.toString("latin1", pos + 4, pos + 8);
    const data = png.subarray(pos + 8, pos + 8 + len);
    if (type === "IHDR") {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0) throw new Error("not an 8-bit, non-interlaced PNG");
      channels = { 2: 3, 6: 4 }[data[9]];
      if (!channels) throw new Error(`PNG colour type ${data[9]} is not RGB(A)`);
    } else if (type === "IDAT") idat.push(data);
    pos += 12 + len;
  }
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const px = Buffer.alloc(stride * height);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    for (let x = 0; x < stride; x++) {
      const v = raw[y * (stride + 1) + 1 + x];
      const a = x >= channels ? px[y * stride + x - channels] : 0;
      const b = y > 0 ? px[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? px[(y - 1) * stride + x - channels] : 0;
      const p = a + b - c;
      const pa = Math.abs(p - a);
      const pb = Math.abs(p - b);
      const pc = Math.abs(p - c);
      const paeth = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      const predictor = [0, a, b, (a + b) >> 1, paeth][filter];
      px[y * stride + x] = (v + predictor) & 0xff;
    }
  }
  const seen = new Set();
  let differ = 0;
  const bg = px.readUIntBE(0, 3);
  for (let i = 0; i < px.length; i += channels) {
    const rgb = px.readUIntBE(i, 3);
    seen.add(rgb);
    if (rgb !== bg) differ++;
  }
  return { colours: seen.size, notBackground: differ / (width * height) };
}
