"""The results board, built from real episodes and opened in a real headless browser.

A tiny ``marstta bench`` run (straight and hybrid_gep on one small easy task, ground
truth) feeds ``marstta board``; Debian's Chromium, driven by Selenium, opens the site
from disk. The checks: one leaderboard row per agent with the numbers of
``summary.md``; an episode page that draws its map and trajectory (a screenshot that is
not blank, the plot's data in the DOM); no network request and no script error on any
page. Without Chromium the browser tests skip, except under CI (``CI=true``), where they
fail. ``MARSTTA_BOARD_SCREENSHOT=FOLDER`` keeps the screenshots there (the README's).
"""

from __future__ import annotations

import io
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

from marstta.board.records import load_records
from marstta.cli import main

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
#: The browser's launch flags: headless, offline, a fresh profile (added per session).
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync")
AGENTS = ("straight", "hybrid_gep")
#: A small easy task: seed 0 of a 16 m easy terrain, 4-8 m apart (straight leaves the
#: map there, hybrid_gep arrives: one failure to list, one success).
BENCH = ["--agents", ",".join(AGENTS), "--seeds", "0", "--difficulty", "easy",
         "--env", "terrain_size_m=16", "--env", "goal_distance_min_m=4",
         "--env", "goal_distance_max_m=8"]
#: Leaderboard columns and the summary.md headings they repeat.
SAME_AS_SUMMARY = {"episodes": "episodes", "success": "success [95% CI]", "spl": "SPL",
                   "entrapped": "entrapped", "rolled_over": "rolled over",
                   "no_path": "no path", "timeout": "timeout",
                   "time_to_goal_s": "time to goal (s, successes)",
                   "wall_time_s": "wall time (s)"}


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("bench") / "results"
    assert main(["bench", *BENCH, "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def site(results, tmp_path_factory) -> Path:
    """The board of ``results`` plus an old record (no replay fields) and a corrupt file."""
    old = tmp_path_factory.mktemp("old") / "results"
    (old / "episodes").mkdir(parents=True)
    first = sorted((results / "episodes").glob("*.json"))[0]
    record = json.loads(first.read_text())
    for name in ("trace", "plans", "collision_steps", "terrain"):
        record.pop(name, None)
    record["spec"]["difficulty"] = "legacy"  # a row and a task of its own
    record["code"] = {"version": "0.0.0", "commit": None, "changes": None}  # stale
    record["key"] = "legacy_" + record["key"]
    (old / "episodes" / "legacy.json").write_text(json.dumps(record))
    failed = {"status": "error", "error": "RuntimeError: the episode broke", "key": "legacy_error",
              "spec": record["spec"], "code": record["code"], "wall_time_s": 0.1}
    (old / "episodes" / "legacy_error.json").write_text(json.dumps(failed))
    (old / "episodes" / "corrupt.json").write_text('{"spec": {"agent": ')
    out = tmp_path_factory.mktemp("site") / "board"
    assert main(["board", str(results), str(old), "--out", str(out)]) == 0
    return out


def _summary_rows(results: Path) -> dict[str, dict[str, str]]:
    """summary.md's table: agent -> heading -> cell."""
    lines = [line for line in (results / "summary.md").read_text().splitlines()
             if line.startswith("|")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = [dict(zip(head, (c.strip() for c in line.strip("|").split("|")), strict=True))
            for line in lines[2:]]
    return {r["agent"]: r for r in rows}


def test_bad_folders_are_refused_or_skipped(tmp_path, capsys, results, site):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["board", str(empty), "--out", str(tmp_path / "b")]) == 2
    assert "holds no episode records" in capsys.readouterr().out
    assert not (tmp_path / "b").exists()
    index = (site / "index.html").read_text()
    assert "corrupt.json" in index and "unreadable or not JSON" in index
    (empty / "notes.txt").write_text("mine")
    assert main(["board", str(results), "--out", str(empty)]) == 2
    assert "holds other files than a board's" in capsys.readouterr().out
    assert (empty / "notes.txt").read_text() == "mine"


def test_records_keep_their_replay_compactly(results):
    for record in load_records([results]).records:
        trace = record["trace"]
        n = len(trace["step"])
        assert n >= 2 and all(len(trace[k]) == n for k in ("x", "y", "speed", "slip",
                                                          "sinkage", "roll", "pitch"))
        assert trace["step"][-1] == record["steps"]
        assert record["terrain"]["seed"] is not None and len(record["terrain"]["sha256"]) == 64
        if record["spec"]["agent"] == "hybrid_gep":
            # the start plan is the first adopted one; every plan is (N, 3) poses
            assert record["plans"][0]["step"] == 0
            assert all(np.asarray(p["poses"]).shape[1] == 3 for p in record["plans"])
            new = {e["step"] for e in record["replan_events"]
                   if e["result"] in ("new", "backout")}
            assert {p["step"] for p in record["plans"]} == new
            assert any(v is not None for v in trace["cross_track"])


# ---- in the browser ---------------------------------------------------------------
@pytest.fixture(scope="module")
def browser():
    """A headless Chromium (Selenium) that logs its network requests and console."""
    why = None
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        why = "selenium is not installed (pip install -e '.[test]')"
    if why is None and not (os.access(CHROMIUM, os.X_OK) and os.access(CHROMEDRIVER, os.X_OK)):
        why = f"no {CHROMIUM} or {CHROMEDRIVER} (apt-get install chromium chromium-driver)"
    if why is not None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"the board's browser test needs a browser under CI: {why}")
        pytest.skip(why)
    profile = tempfile.mkdtemp(prefix="marstta-board-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in (*FLAGS, f"--user-data-dir={profile}", "--window-size=1280,1000"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"performance": "ALL", "browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def _open(driver, page: Path) -> None:
    """Load ``page``; fail on any request that is not to a file, or on a script error."""
    driver.get_log("performance")  # drop what came before
    driver.get_log("browser")
    driver.get(page.as_uri())
    driver.find_element("css selector", "#app > nav")  # the script ran
    sent = [json.loads(e["message"])["message"] for e in driver.get_log("performance")]
    # every request but those of the browser's own pages (its start page, chrome://)
    urls = [m["params"]["request"]["url"] for m in sent
            if m["method"] == "Network.requestWillBeSent"
            and not m["params"].get("documentURL", "").startswith("chrome://")]
    assert page.as_uri() in urls, "the performance log did not record the page itself"
    offsite = [u for u in urls if not u.startswith(("file://", "data:"))]
    assert not offsite, f"{page.name} requested {offsite}"
    errors = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    assert not errors, f"{page.name} logged {errors}"


def _keep(driver, name: str) -> None:
    folder = os.environ.get("MARSTTA_BOARD_SCREENSHOT")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        size = driver.get_window_size()
        driver.set_window_size(1200, 1000)
        driver.save_screenshot(str(Path(folder) / name))
        driver.set_window_size(size["width"], size["height"])


def test_leaderboard_equals_the_summary(browser, site, results):
    _open(browser, site / "index.html")
    rows = browser.execute_script("""
        return [...document.querySelectorAll('[data-testid=leaderboard] tbody tr')].map(
          (tr) => ({mark: tr.querySelector('td.mark').textContent,
                    ...Object.fromEntries([...tr.querySelectorAll('td[data-column]')].map(
                      (td) => [td.dataset.column, td.textContent]))}));""")
    shown = {r["agent"]: r for r in rows if r["difficulty"] == "easy"}
    assert sorted(shown) == sorted(AGENTS) and len(rows) == len(AGENTS) + 1  # + the legacy
    assert all(r["mark"] == "current" for r in shown.values())
    assert [r["mark"] for r in rows if r["difficulty"] == "legacy"] == [
        "stale: 2 episodes of other code than this"]
    summary = _summary_rows(results)
    for agent in AGENTS:
        for column, heading in SAME_AS_SUMMARY.items():
            assert shown[agent][column] == summary[agent][heading], (agent, column)
    _keep(browser, "index.png")
    browser.find_element("css selector", "th").click()  # sorts by agent
    first = browser.find_element("css selector", "tbody tr td").text
    assert first == sorted(r["agent"] for r in rows)[0]


def _colours(png: bytes) -> int:
    import matplotlib.image as mpimg

    img = mpimg.imread(io.BytesIO(png), format="png")[..., :3]
    return len(np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0))


def test_episode_page_draws_map_and_trajectory(browser, site, results):
    record = next(r for r in load_records([results]).records
                  if r["spec"]["agent"] == "hybrid_gep")
    _open(browser, site / "episodes" / f"{record['key']}.html")
    svg_map = browser.find_element("css selector", "[data-testid=map]")
    assert _colours(svg_map.screenshot_as_png) > 50  # the map image, not a blank box
    drawn = browser.execute_script("""
        const map = document.querySelector('[data-testid=map]');
        return {image: map.querySelector('image').getAttribute('href'),
                segments: map.querySelectorAll('.trajectory polyline').length,
                plans: map.querySelectorAll('.plans polyline').length,
                channels: document.querySelectorAll('[data-testid=timeline] svg polyline').length,
                points: window.BOARD.record.trace.x.length};""")
    assert drawn["points"] == len(record["trace"]["x"])
    assert drawn["segments"] == drawn["points"] - 1  # one slip-coloured piece per interval
    assert drawn["plans"] == 1 and drawn["channels"] >= 6
    assert (site / "episodes" / drawn["image"]).resolve().is_file()
    _keep(browser, "episode.png")


def test_task_failures_and_old_records_render(browser, site, results):
    task = next((site / "tasks").glob("easy__*.html"))
    _open(browser, task)
    assert len(browser.find_elements("css selector", "[data-testid=map] .trajectory polyline")
               ) == len(AGENTS)
    _open(browser, site / "failures.html")
    listed = browser.execute_script(
        "return [...document.querySelectorAll('section li a')].map((a) => a.href);")
    failed = [r for r in load_records([results]).records if r["outcome"] != "success"]
    # every failed episode is listed once (the legacy record repeats the first one)
    legacy = sum("legacy_" in url for url in listed)
    assert sorted(u.rsplit("/", 1)[1] for u in listed if "legacy_" not in u) == sorted(
        f"{r['key']}.html" for r in failed)
    assert legacy == 1 + (sorted(results.glob("episodes/*.json"))[0].stem
                          in {r["key"] for r in failed})  # + the episode that broke
    legacy = next(p for p in (site / "episodes").glob("legacy_*.html") if "error" not in p.name)
    _open(browser, legacy)
    missing = browser.find_element("css selector", "[data-testid=missing]").text
    assert "the map" in missing and "the timeline" in missing
    _open(browser, site / "episodes" / "legacy_error.html")
    assert "the episode broke" in browser.find_element("css selector", "pre.error").text
