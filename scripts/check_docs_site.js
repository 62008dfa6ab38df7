// Open every page of the built documentation site in headless Chromium (playwright-core), as a reader
// would, and report what a reader would see go wrong: console errors, page errors, failed requests,
// images that did not load and videos that cannot play. Screenshots the pages asked for.
// Driven by scripts/check_docs_site.py, which serves the site and reads the JSON this prints.
// usage: node check_docs_site.js CONFIG.json   (base, pages, screens: [[page, png]], chromium, width, height)
const fs = require("fs");
const { chromium } = require("playwright-core");

(async () => {
  const config = JSON.parse(fs.readFileSync(process.argv[2], "utf8"));
  const browser = await chromium.launch({
    executablePath: config.chromium,
    args: ["--no-sandbox", "--autoplay-policy=no-user-gesture-required", "--use-gl=swiftshader"],
  });
  const context = await browser.newContext({ viewport: { width: config.width, height: config.height } });
  const results = [];
  const shots = new Map(config.screens);
  for (const path of config.pages) {
    const page = await context.newPage();
    const problems = [];
    page.on("console", (msg) => { if (msg.type() === "error") problems.push(`console error: ${msg.text()}`); });
    page.on("pageerror", (err) => problems.push(`page error: ${err.message}`));
    page.on("requestfailed", (req) => {
      // Chromium aborts a video's download once it has what it needs: not a failure.
      if (req.failure().errorText.includes("ERR_ABORTED") && req.resourceType() === "media") return;
      problems.push(`request failed: ${req.url()} (${req.failure().errorText})`);
    });
    page.on("response", (res) => { if (res.status() >= 400) problems.push(`HTTP ${res.status()}: ${res.url()}`); });
    let images = 0, videos = 0;
    try {
      await page.goto(config.base + path, { waitUntil: "load", timeout: 30000 });
      // Scroll through the page so lazily loaded images load, then wait for every image to settle.
      await page.evaluate(async () => {
        for (let y = 0; y < document.body.scrollHeight; y += 800) { window.scrollTo(0, y); await new Promise(r => setTimeout(r, 20)); }
        window.scrollTo(0, 0);
        await Promise.all([...document.images].map(img => img.complete ? null : new Promise(r => { img.onload = img.onerror = r; })));
      });
      const broken = await page.evaluate(() => [...document.images]
        .filter(img => !(img.complete && img.naturalWidth > 0)).map(img => img.getAttribute("src")));
      images = await page.evaluate(() => document.images.length);
      for (const src of broken) problems.push(`broken image: ${src}`);
      // Every video must load its metadata (a real, decodable file with a duration).
      const videoStates = await page.evaluate(async () => Promise.all([...document.querySelectorAll("video")].map(v =>
        new Promise(resolve => {
          const src = v.currentSrc || v.src || (v.querySelector("source") || {}).src || "";
          const done = () => resolve({ src, ready: v.readyState, duration: v.duration, error: v.error && v.error.code });
          if (v.readyState >= 1 || v.error) return done();
          v.addEventListener("loadedmetadata", done, { once: true });
          v.addEventListener("error", done, { once: true });
          v.preload = "metadata"; v.load();
          setTimeout(done, 15000);
        }))));
      videos = videoStates.length;
      for (const v of videoStates) {
        if (v.error || v.ready < 1 || !(v.duration > 0)) problems.push(`video does not play: ${v.src} (readyState ${v.ready}, error ${v.error})`);
      }
      if (shots.has(path)) await page.screenshot({ path: shots.get(path), fullPage: false });
    } catch (err) {
      problems.push(`could not open: ${err.message.split("\n")[0]}`);
    }
    results.push({ path, images, videos, problems });
    await page.close();
  }
  await browser.close();
  process.stdout.write(JSON.stringify(results));
})().catch((err) => { console.error(err); process.exit(2); });
