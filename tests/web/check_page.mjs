// The web page in a real browser: serves the folder `cargo xtask web` wrote on 127.0.0.1, opens
// it in headless Chromium (SwiftShader gives it WebGL2 without a GPU) over the DevTools protocol
// and uses it as a student would, with real waiting between steps:
//
//  1. the page loads with nothing in the console's errors, its first frame comes, the canvas is
//     drawn (a screenshot with the window's many colours, not a blank or a loading line);
//  2. a drag on the air-content knob changes the plotted p1 (the plot area's pixels change) and
//     the summary's peak p1, and that peak is the desktop's for the same value (`hydrodrive run
//     --set fluid.air_content_pct=… --json`, when the command line is given);
//  3. a lesson preset opens from the preset list (its lesson shown, its run made), and a circuit
//     of elements from the circuit list (its run made in the page: its first node's peak is the
//     desktop's, `hydrodrive run --preset … --json`);
//  4. files: a preset opened through the browser's file picker, Save as… and Save CSV… as
//     downloads (the CSV has the run's samples);
//  5. the fit runs to convergence on the shipped recording, opened through the file picker,
//     the Sensitivity view makes its table, and a circuit's Sensitivity view its table of
//     every figure (the first-ranked parameter's S on each figure shown the desktop's,
//     `hydrodrive sensitivity --preset … --json`), none holding the page for more than
//     MAX_STALL_MS at a time (the page's own requestAnimationFrame timestamps);
//  6. the frame rate while a knob is dragged in Transient with three pins, over FPS_SECONDS.
//
//   npm install --prefix tests/web        (playwright-core only: no browser download)
//   node tests/web/check_page.mjs target/web [--shot screenshots/web.png] [--cli target/debug/hydrodrive]
//        [--recording assets/recordings/paper-160-ideal-bench.csv] [--fps-seconds 20]
//
// The app writes where its widgets are and what it shows to the canvas's `data-probe` attribute
// when the page is opened with `?probe` (src/app/probe.rs); that is how this finds the knob.
// CHROMIUM names the browser (default /usr/bin/chromium, Debian's `chromium`). Prints one line
// of JSON with what it measured; exits 1 if a check fails.

import { createServer } from "node:http";
import { readFile, writeFile } from "node:fs/promises";
import { execFileSync } from "node:child_process";
import { extname, join, normalize } from "node:path";
import { inflateSync } from "node:zlib";
import { chromium } from "playwright-core";

const args = process.argv.slice(2);
const dir = args[0];
const option = (name, fallback) => {
  const i = args.indexOf(name);
  return i > 0 && i + 1 < args.length ? args[i + 1] : fallback;
};
if (!dir || dir.startsWith("--")) {
  console.error(
    "usage: node tests/web/check_page.mjs WEB_DIR [--shot PNG] [--cli HYDRODRIVE] [--recording CSV] [--fps-seconds S]",
  );
  process.exit(2);
}
const shot = option("--shot");
const cli = option("--cli");
const recording = option("--recording", "assets/recordings/paper-160-ideal-bench.csv");
const fpsSeconds = Number(option("--fps-seconds", "20"));
// How Chromium puts the page's frames on its (headless) screen: "software", or "gpu" through
// SwiftShader as WebGL is. With "gpu", a trace had Chromium's GPU process busy 1.46 s of 2 s in
// SkiaOutputSurfaceImplOnGpu::SwapBuffers while the page's main thread idled (bench/README.md):
// the page's frames then measure that swap more than the page.
const compositing = option("--compositing", "software");

/** How long the app may take to draw its first frame before the check gives up [ms]. */
const FIRST_FRAME_TIMEOUT_MS = 60000;
/** How long the page runs after its first frame before the screenshot [ms]. */
const SETTLE_MS = 3000;
/** The longest the fit may hold the page between two of its frames [ms]. */
const MAX_STALL_MS = 100;
/** How long a run or a fit may take in this browser before the check gives up [ms]. */
const RUN_TIMEOUT_MS = 60000;
const FIT_TIMEOUT_MS = 600000;
/** Peak p1 of the page against the desktop's for the same knob value: the same solver, the
 * same parameters, another compiler and floating-point library (wasm's libm) [relative]. */
const PEAK_AGREEMENT = 1e-6;
/** A circuit's S in the page against the desktop's: a difference of two runs over a step of
 * 0.1 %, so the runs' last bits count a thousandfold [relative]. */
const SENSITIVITY_AGREEMENT = 1e-4;
/** The fewest frames a second the page may draw while a knob is dragged (the aim is 30). */
const MIN_DRAG_FPS = 8;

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
const url = `http://127.0.0.1:${server.address().port}/?probe`;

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
    ...(compositing === "software" ? ["--disable-gpu-compositing"] : []),
  ],
});
const failures = [];
const errors = [];
const result = {};
const check = (ok, why) => {
  if (!ok) failures.push(why);
  return ok;
};
let page;
try {
  // The desktop's screenshots are of egui's dark look; the page follows the browser's scheme.
  page = await browser.newPage({
    viewport: { width: 1400, height: 900 },
    colorScheme: "dark",
    acceptDownloads: true,
  });
  page.on("console", (m) => {
    if (m.type() === "error") errors.push(m.text());
  });
  page.on("pageerror", (e) => errors.push(String(e)));

  // 1. The page loads and draws.
  result.compositing = compositing;
  const opened = Date.now();
  await page.goto(url);
  const canvas = page.locator("#hydrodrive[data-first-frame-ms]");
  await canvas.waitFor({ state: "attached", timeout: FIRST_FRAME_TIMEOUT_MS });
  result.first_frame_ms = Number(await canvas.getAttribute("data-first-frame-ms"));
  result.first_frame_seen_after_ms = Date.now() - opened;
  await page.waitForTimeout(SETTLE_MS);
  const start = await settled();
  const png = await page.screenshot();
  if (shot) await writeFile(shot, png);
  const picture = pictureOf(decodePng(png));
  Object.assign(result, picture, await renderer());
  result.loading_line_left = (await page.locator("#loading").count()) > 0;
  check(!result.loading_line_left, "the loading line is still there");
  // The explorer's window has text, plots in several colours and a dark background: thousands
  // of colours over a good part of the picture. A blank canvas has one.
  check(picture.colours >= 200 && picture.not_background >= 0.05, "the canvas looks blank");

  // 2. A drag on the air knob.
  const knob = "knob:fluid.air_content_pct";
  check(start.widgets[knob], `no ${knob} on the page`);
  const before = {
    air: start.values[knob],
    peak: start.values["summary.peak_p1_mpa"],
    // Inside the p1 plot's frame: the curve's own pixels, not the axes' labels.
    plot: await page.screenshot({ clip: clip(start.widgets["plot:0"]) }),
  };
  const [x, y, w, h] = start.widgets[knob];
  await drag(x + 0.15 * Math.min(w, 100), x + 0.7 * Math.min(w, 100), y + h / 2, 12);
  const after = await settled((p) => p.values[knob] !== before.air);
  const plotAfter = await page.screenshot({ clip: clip(start.widgets["plot:0"]) });
  const changed = differingShare(decodePng(before.plot), decodePng(plotAfter));
  result.drag = {
    air_before_pct: before.air,
    air_after_pct: after.values[knob],
    peak_p1_before_mpa: before.peak,
    peak_p1_after_mpa: after.values["summary.peak_p1_mpa"],
    plot_pixels_changed: Number(changed.toFixed(4)),
  };
  check(changed > 0.002, "the p1 plot did not change with the knob");
  check(
    after.values["summary.peak_p1_mpa"] !== before.peak,
    "the summary's peak p1 did not move with the knob",
  );
  if (cli) {
    const desktop = JSON.parse(
      execFileSync(cli, [
        "run",
        "--preset",
        after.values.preset,
        "--set",
        `fluid.air_content_pct=${after.values[knob]}`,
        "--json",
      ]).toString(),
    );
    const peak = desktop.summary?.peak_p1_mpa ?? desktop.peak_p1_mpa;
    result.drag.desktop_peak_p1_mpa = peak;
    const off = Math.abs(after.values["summary.peak_p1_mpa"] - peak) / Math.abs(peak);
    result.drag.relative_difference = off;
    check(off <= PEAK_AGREEMENT, `peak p1 ${after.values["summary.peak_p1_mpa"]} MPa, the desktop's ${peak} MPa`);
  }

  // 3. A lesson preset from the list.
  const lesson = "lesson-overshoot-and-valve-lag";
  await choosePreset(lesson);
  const inLesson = await settled((p) => p.values["summary.preset"] === lesson);
  result.lesson = { preset: inLesson.values.preset, lesson_shown: Boolean(inLesson.widgets.lesson) };
  check(inLesson.widgets.lesson, "the lesson's text is not shown");
  // A circuit of elements, its run made in the page.
  const circuit = "circuit-water-hammer";
  await choosePreset(circuit, "circuit");
  const inCircuit = await settled((p) => p.values["circuit.preset"] === circuit);
  result.circuit = {
    preset: inCircuit.values["circuit.preset"],
    node: inCircuit.values["circuit.first_node"],
    peak_mpa: inCircuit.values["circuit.first_node_peak_mpa"],
  };
  if (cli) {
    const desktop = JSON.parse(execFileSync(cli, ["run", "--preset", circuit, "--json"]).toString());
    const peak = desktop.nodes[0].peak_mpa;
    result.circuit.desktop_peak_mpa = peak;
    const off = Math.abs(result.circuit.peak_mpa - peak) / Math.abs(peak);
    result.circuit.relative_difference = off;
    check(off <= PEAK_AGREEMENT, `${circuit}'s peak ${result.circuit.peak_mpa} MPa, the desktop's ${peak} MPa`);
  }

  // 4. Files: Open… through the picker, Save as… and Save CSV… as downloads.
  const presetFile = "presets/lesson-air-and-stiffness.toml";
  await pickFile("button:Open…", presetFile);
  const openedFile = await settled((p) => p.values["summary.preset"] === "lesson-air-and-stiffness");
  check(openedFile.values.preset === "lesson-air-and-stiffness.toml", "Open… did not load the picked preset");
  const toml = await downloaded("button:Save as…");
  check(/^name = "lesson-air-and-stiffness"$/m.test(toml.text), "Save as… did not give the preset");
  const csv = await downloaded("button:Save CSV…");
  const lines = csv.text.trim().split("\n");
  result.files = {
    opened: openedFile.values.preset,
    saved_preset: toml.name,
    saved_csv: csv.name,
    csv_rows: lines.length - 1,
    trace_samples: openedFile.values["trace.samples"],
  };
  check(lines[0].startsWith("t_s,p1_mpa,"), "the CSV's header is not run --csv's");
  check(lines.length - 1 === openedFile.values["trace.samples"], "the CSV lacks samples of the run");

  // 5. The fit, on the shipped recording.
  await choosePreset("paper-160-ideal");
  await settled((p) => p.values["summary.preset"] === "paper-160-ideal");
  await pickFile("button:Open measured…", recording);
  await waitProbe((p) => p.values["fit.measured"], RUN_TIMEOUT_MS);
  await click("button:Fit…");
  const free = "free:fluid.air_content_pct";
  await click(free);
  await waitProbe((p) => p.widgets["button:Fit"], RUN_TIMEOUT_MS);
  await startFrameClock();
  const fitStarted = Date.now();
  await click("button:Fit");
  // It starts (a missed tick would leave the button off, and the wait below would be long).
  await waitProbe((p) => p.values["fit.running"] === 1 || p.values["fit.converged"] !== undefined, 10000);
  const fitted = await waitProbe(
    (p) => p.values["fit.converged"] !== undefined || p.values["fit.error"],
    FIT_TIMEOUT_MS,
  );
  const frames = await stopFrameClock();
  result.fit = {
    recording,
    seconds: (Date.now() - fitStarted) / 1000,
    converged: fitted.values["fit.converged"] === 1,
    solves: fitted.values["fit.solves"],
    air_pct: fitted.values[`fit.value:fluid.air_content_pct`],
    error: fitted.values["fit.error"],
    page_frames: frames.count,
    longest_frame_gap_ms: Number(frames.longest.toFixed(1)),
    gaps: frames.gaps,
  };
  check(result.fit.converged, `the fit did not converge (${fitted.values["fit.error"] ?? "no result"})`);
  check(
    Math.abs(result.fit.air_pct - 1.5) < 0.05,
    `the fit gave ${result.fit.air_pct} % air; the recording was made with 1.5 %`,
  );
  check(frames.longest <= MAX_STALL_MS, `the fit held the page for ${frames.longest.toFixed(0)} ms`);

  // 5b. The Sensitivity view's table, made in slices too.
  await startFrameClock();
  const tableStarted = Date.now();
  await click("button:Sensitivity");
  const table = await waitProbe(
    (p) => p.values["sensitivity.current"] === 1 && p.values["sensitivity.running"] === 0,
    FIT_TIMEOUT_MS,
  );
  const tableFrames = await stopFrameClock();
  result.sensitivity = {
    seconds: (Date.now() - tableStarted) / 1000,
    figures: table.values["sensitivity.figures"],
    longest_frame_gap_ms: Number(tableFrames.longest.toFixed(1)),
  };
  check(table.values["sensitivity.figures"] > 0, "the sensitivity table is empty");
  check(
    tableFrames.longest <= MAX_STALL_MS,
    `the sensitivity table held the page for ${tableFrames.longest.toFixed(0)} ms`,
  );
  await click("button:Traces");

  // 5c. A circuit's Sensitivity table, made in slices too: every figure of the cylinder from
  // the same runs (two a parameter, each run a few of the solver's steps at a time).
  const sensitive = "circuit-cylinder";
  await choosePreset(sensitive, "circuit");
  await settled((p) => p.values["circuit.preset"] === sensitive);
  await click("button:Sensitivity");
  await waitProbe((p) => p.widgets["button:Make the table"]);
  await startFrameClock();
  const circuitTableStarted = Date.now();
  await click("button:Make the table");
  // It starts (a missed click would leave no job, and the wait below would be long).
  await waitProbe(
    (p) => p.values["circuit.sensitivity.running"] === 1 || p.values["circuit.sensitivity.figures"] !== undefined,
    10000,
  );
  const circuitTable = await waitProbe(
    (p) =>
      p.values["circuit.sensitivity.running"] === 0 &&
      (p.values["circuit.sensitivity.figures"] !== undefined || p.values["circuit.sensitivity.error"]),
    FIT_TIMEOUT_MS,
  );
  const circuitFrames = await stopFrameClock();
  const v = circuitTable.values;
  const shownS = Object.keys(v)
    .filter((k) => k.startsWith("circuit.sensitivity.s:"))
    .map((k) => [k.slice("circuit.sensitivity.s:".length), v[k]]);
  result.circuit_sensitivity = {
    preset: sensitive,
    seconds: (Date.now() - circuitTableStarted) / 1000,
    figures: v["circuit.sensitivity.figures"],
    rows: v["circuit.sensitivity.rows"],
    solves: v["circuit.sensitivity.solves"],
    ranked_by: v["circuit.sensitivity.ranked_by"],
    top_key: v["circuit.sensitivity.top_key"],
    s: Object.fromEntries(shownS),
    error: v["circuit.sensitivity.error"],
    page_frames: circuitFrames.count,
    longest_frame_gap_ms: Number(circuitFrames.longest.toFixed(1)),
  };
  check(
    v["circuit.sensitivity.figures"] > 0 && v["circuit.sensitivity.rows"] > 0 && shownS.length > 0,
    `the circuit's sensitivity table is empty (${v["circuit.sensitivity.error"] ?? "no error"})`,
  );
  check(
    circuitFrames.longest <= MAX_STALL_MS,
    `the circuit's sensitivity table held the page for ${circuitFrames.longest.toFixed(0)} ms`,
  );
  if (cli && shownS.length > 0) {
    const desktop = JSON.parse(
      execFileSync(cli, [
        "sensitivity",
        "--preset",
        sensitive,
        "--figure",
        shownS.map(([f]) => f).join(","),
        "--json",
      ]).toString(),
    );
    let worst = 0;
    for (const [figure, s] of shownS) {
      const there = desktop.sensitivity[figure]?.[result.circuit_sensitivity.top_key];
      const off = Math.abs(s - there) / Math.abs(there);
      worst = Math.max(worst, Number.isFinite(off) ? off : Infinity);
      check(
        off <= SENSITIVITY_AGREEMENT,
        `${sensitive}: S of ${figure} to ${result.circuit_sensitivity.top_key} ${s}, the desktop's ${there}`,
      );
    }
    result.circuit_sensitivity.desktop_solves = desktop.solves;
    result.circuit_sensitivity.worst_relative_difference = worst;
    check(desktop.solves === v["circuit.sensitivity.solves"], "the page made another number of runs than the desktop");
  }
  await click("button:Traces");
  await choosePreset("paper-160-ideal");
  await settled((p) => p.values["summary.preset"] === "paper-160-ideal");

  // 6. The frame rate while a knob is dragged in Transient with three pins.
  if (fpsSeconds > 0) {
    await click("button:Transient");
    for (let i = 0; i < 3; i++) {
      await click("button:Pin");
      await page.waitForTimeout(300);
    }
    const pinned = await settled((p) => p.values.pins === 3);
    const [kx, ky, kw, kh] = pinned.widgets[knob];
    const appFrames0 = Number(await canvas.getAttribute("data-frames"));
    await startFrameClock();
    const t0 = Date.now();
    const rail = Math.min(kw, 100);
    await page.mouse.move(kx + 0.2 * rail, ky + kh / 2);
    await page.mouse.down();
    for (let i = 0; Date.now() - t0 < fpsSeconds * 1000; i++) {
      // Back and forth over the rail, a step every 16 ms of real time.
      const phase = (i % 60) / 60;
      const f = 0.2 + 0.6 * (phase < 0.5 ? 2 * phase : 2 - 2 * phase);
      await page.mouse.move(kx + f * rail, ky + kh / 2);
      await page.waitForTimeout(16);
    }
    await page.mouse.up();
    const seconds = (Date.now() - t0) / 1000;
    const clock = await stopFrameClock();
    const appFrames = Number(await canvas.getAttribute("data-frames")) - appFrames0;
    result.drag_fps = {
      seconds: Number(seconds.toFixed(1)),
      app_frames_per_s: Number((appFrames / seconds).toFixed(1)),
      page_frames_per_s: Number((clock.count / seconds).toFixed(1)),
      longest_frame_gap_ms: Number(clock.longest.toFixed(1)),
    };
    // The aim is 30 (bench/README.md); below this the page would not follow a hand at all.
    check(result.drag_fps.app_frames_per_s >= MIN_DRAG_FPS, `the page drew ${result.drag_fps.app_frames_per_s} frames a second while dragged`);
  }
} catch (e) {
  failures.push(String(e?.stack ?? e));
} finally {
  result.console_errors = errors;
  if (errors.length) failures.push(`${errors.length} errors in the console`);
  await browser.close();
  server.close();
}
console.log(JSON.stringify({ ...result, failures }));
process.exit(failures.length ? 1 : 0);

// --- driving the page ------------------------------------------------------------------------

/** The app's probe: `{widgets: {name: [x, y, w, h]}, values: {name: value}}`. */
async function probe() {
  const text = await page.locator("#hydrodrive").getAttribute("data-probe");
  return text ? JSON.parse(text) : { widgets: {}, values: {} };
}

/** Waits (really: the page runs meanwhile) until `ok(probe)` holds; its probe. */
async function waitProbe(ok, timeout = RUN_TIMEOUT_MS) {
  const until = Date.now() + timeout;
  for (;;) {
    const p = await probe();
    if (ok(p)) return p;
    if (Date.now() > until) {
      throw new Error(`timed out waiting for the page (${ok}); it shows ${JSON.stringify(p.values)}`);
    }
    await page.waitForTimeout(50);
  }
}

/** Waits until `ok(probe)` holds and the engine has nothing left to compute. */
async function settled(ok = () => true) {
  return waitProbe((p) => ok(p) && p.values.busy === 0 && p.values["summary.peak_p1_mpa"] !== undefined);
}

/** Clicks the middle of the widget `name`, once the app has drawn it. */
async function click(name) {
  const p = await waitProbe((q) => q.widgets[name]);
  const [x, y, w, h] = p.widgets[name];
  // As a hand does it: onto the widget, press, release, a frame or more apart.
  await page.mouse.move(x + Math.min(w / 2, 40), y + h / 2);
  await page.waitForTimeout(50);
  await page.mouse.down();
  await page.waitForTimeout(50);
  await page.mouse.up();
  await page.waitForTimeout(200);
}

/** Picks `name` in the preset list, scrolling the list until it shows. */
async function choosePreset(name, list = "preset") {
  await click(list);
  const item = `preset:${name}`;
  const shown = (q) => Object.keys(q.widgets).filter((k) => k.startsWith("preset:"));
  // Up to its top, then down, until the item shows.
  for (let i = 0; i < 60; i++) {
    const p = await waitProbe((q) => shown(q).length > 0);
    if (p.widgets[item]) break;
    // Over the list (an item of it that shows), the wheel scrolls it.
    const [x, y, w, h] = p.widgets[shown(p)[0]];
    await page.mouse.move(x + w / 2, y + h / 2);
    await page.mouse.wheel(0, i < 20 ? -60 : 60);
    await page.waitForTimeout(100);
  }
  // egui scrolls smoothly: wait for the item to stop moving before pressing it.
  let last = "";
  for (let i = 0; i < 50; i++) {
    const at = JSON.stringify((await probe()).widgets[item]);
    if (at === last) break;
    last = at;
    await page.waitForTimeout(150);
  }
  await click(item);
}

/** Presses at x0, moves to x1 in `steps` with a frame's wait each, releases. */
async function drag(x0, x1, y, steps) {
  await page.mouse.move(x0, y);
  await page.mouse.down();
  for (let i = 1; i <= steps; i++) {
    await page.mouse.move(x0 + ((x1 - x0) * i) / steps, y);
    await page.waitForTimeout(30);
  }
  await page.mouse.up();
}

/** Clicks the file button `name` and gives the browser's file picker `file`. */
async function pickFile(name, file) {
  const chooser = page.waitForEvent("filechooser", { timeout: RUN_TIMEOUT_MS });
  await click(name);
  await (await chooser).setFiles(file);
}

/** Clicks the button `name` and reads the download it starts: its name and text. */
async function downloaded(name) {
  const download = page.waitForEvent("download", { timeout: RUN_TIMEOUT_MS });
  await click(name);
  const d = await download;
  return { name: d.suggestedFilename(), text: (await readFile(await d.path())).toString() };
}

/** Starts counting the page's frames (requestAnimationFrame's timestamps). */
async function startFrameClock() {
  await page.evaluate(() => {
    const clock = { last: null, count: 0, longest: 0, on: true, gaps: [] };
    window.__frameClock = clock;
    const canvas = document.getElementById("hydrodrive");
    const tick = (t) => {
      if (!clock.on) return;
      if (clock.last !== null) {
        clock.longest = Math.max(clock.longest, t - clock.last);
        // The gap, and how long the app's last frame took in its own code [ms].
        clock.gaps.push([Math.round(t - clock.last), Number(canvas.getAttribute("data-ui-ms"))]);
      }
      clock.last = t;
      clock.count++;
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  });
}

/** Stops the frame clock: frames counted and the longest gap between two [ms]. */
async function stopFrameClock() {
  return page.evaluate(() => {
    const c = window.__frameClock;
    c.on = false;
    return { count: c.count, longest: c.longest, gaps: c.gaps };
  });
}

/** The clip of a probe rectangle. */
function clip([x, y, width, height]) {
  return { x, y, width, height };
}

/** The browser's WebGL2 renderer. */
async function renderer() {
  return page.evaluate(() => {
    const gl = document.createElement("canvas").getContext("webgl2");
    const info = gl?.getExtension("WEBGL_debug_renderer_info");
    return {
      webgl2: Boolean(gl),
      gl_renderer: info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : null,
    };
  });
}

// --- pictures --------------------------------------------------------------------------------

/** An 8-bit RGB(A), non-interlaced PNG's pixels: `{width, height, channels, px}`. */
function decodePng(png) {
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
  return { width, height, channels, px };
}

/** The distinct colours of a picture, and the share of pixels unlike its top-left one. */
function pictureOf({ width, height, channels, px }) {
  const seen = new Set();
  let differ = 0;
  const bg = px.readUIntBE(0, 3);
  for (let i = 0; i < px.length; i += channels) {
    const rgb = px.readUIntBE(i, 3);
    seen.add(rgb);
    if (rgb !== bg) differ++;
  }
  return { colours: seen.size, not_background: Number((differ / (width * height)).toFixed(3)) };
}

/** The share of pixels that differ between two pictures of one size. */
function differingShare(a, b) {
  if (a.width !== b.width || a.height !== b.height) return 1;
  let differ = 0;
  for (let i = 0; i < a.px.length; i += a.channels) {
    if (a.px.readUIntBE(i, 3) !== b.px.readUIntBE(i, 3)) differ++;
  }
  return differ / (a.width * a.height);
}
