#!/usr/bin/env node
// Drive a live `telesurg run --live --operator foxglove` session from Lichtblick's own Teleop and Publish
// panels, headless, and screenshot it: how docs/foxglove/operator_live_*.png were taken.
//
// usage: node scripts/foxglove_teleop_shots.js APP_URL WS_URL OUT_DIR
//   APP_URL  the built Lichtblick served with the layout at /data/layout.json, e.g. by foxglove-view's serve.py:
//            serve.py --app .../foxglove-view/app --mcap ANY_FILE --layout docs/foxglove_operator_layout.json --port 8790
//   WS_URL   the session's live server, e.g. ws://127.0.0.1:8766
// Needs playwright-core and chromium as foxglove-view installs them (NODE_PATH=~/.cache/foxglove-view/node_modules).
// Steps: connect, press the Publish panel's Send (target 5 cm up), hold the Teleop's down button 3 s,
// press Let go; a screenshot and the page text after each. Software WebGL is slow: give the session
// minutes of sim time at --realtime 1, and a lighter scene (simulation.scene_rate=10).
"use strict";
const fs = require("fs");
const path = require("path");
const { chromium } = require("playwright-core");

const [base, ws, outDir] = process.argv.slice(2);
if (!base || !ws || !outDir) {
  console.error("usage: foxglove_teleop_shots.js APP_URL WS_URL OUT_DIR");
  process.exit(2);
}

(async () => {
  fs.mkdirSync(outDir, { recursive: true });
  const log = fs.createWriteStream(path.join(outDir, "console.log"));
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || "/usr/lib/chromium/chromium",
    headless: true,
    args: ["--use-angle=swiftshader", "--use-gl=angle", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
           "--enable-webgl", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1920,1080"],
  });
  const context = await browser.newContext({ viewport: { width: 1920, height: 1080 }, deviceScaleFactor: 1,
                                             colorScheme: "light" });
  const page = await context.newPage();
  page.on("console", (m) => log.write(`[${m.type()}] ${m.text()}\n`));
  page.on("pageerror", (e) => log.write(`[pageerror] ${e.stack || e}\n`));
  const url = `${base}/?ds=foxglove-websocket&ds.url=${encodeURIComponent(ws)}` +
              `&layoutUrl=${encodeURIComponent(base + "/data/layout.json")}`;
  await page.goto(url, { waitUntil: "load" });
  await page.waitForSelector("canvas", { timeout: 60000 }).catch(() => log.write("no canvas\n"));
  await page.waitForTimeout(15000);
  const shot = async (name) => {
    await page.screenshot({ path: path.join(outDir, name + ".png"), timeout: 120000 });
    fs.writeFileSync(path.join(outDir, name + ".txt"), await page.evaluate(() => document.body.innerText));
    console.log("wrote", name, new Date().toISOString());
  };
  await shot("1_connected");
  // force: the page re-renders at the data rate, so Playwright's "stable" check never settles
  await page.getByRole("button", { name: "Send" }).first().click({ timeout: 10000, force: true });
  console.log("sent target", new Date().toISOString());
  await page.waitForTimeout(5000);
  await shot("2_after_send");
  // The Teleop pad's buttons are svg <g role="button"> in the order up, down, left, right.
  const box = await page.locator('svg g[role="button"]').nth(1).boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  console.log("teleop down pressed", new Date().toISOString());
  await page.waitForTimeout(3000);
  await page.mouse.up();
  console.log("teleop released", new Date().toISOString());
  await page.waitForTimeout(4000);
  await shot("3_after_teleop");
  await page.getByRole("button", { name: "Let go" }).first().click({ timeout: 10000, force: true });
  console.log("let go", new Date().toISOString());
  await page.waitForTimeout(6000);
  await shot("4_after_let_go");
  await browser.close();
  log.end();
})().catch((e) => {
  console.error(e);
  process.exit(1);
});
