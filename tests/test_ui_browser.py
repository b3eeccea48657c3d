"""The studio in a real headless Chromium (Debian's /usr/bin/chromium driven by playwright)."""

from __future__ import annotations

import contextlib
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from urllib.parse import urlparse

import pytest
from studio_fixture import running_studio, wait_until

from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.ui.plots import WINDOW_S

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
ROOT = Path(__file__).resolve().parent.parent
TRUNK_POSITION_JS = """() => {
  const ref = window.__viserMutable?.nodeRefFromName?.['/trunk'];
  const node = ref && (ref.current ?? ref);
  return node && node.position ? node.position.toArray() : null;
}"""

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(shutil.which(CHROMIUM) is None, reason=f"{CHROMIUM} is not installed (apt install chromium)"),
]


def row_of(page, label: str):
    """The GUI row (label + widget) whose label is exactly `label`."""
    return page.locator("label", has_text=label).first.locator(
        "xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]"
    )


def click(locator) -> None:
    """Click through the DOM: playwright's stability checks take seconds at software-WebGL frame rates."""
    locator.evaluate("e => e.click()")


@contextlib.contextmanager
def studio_page(url: str, on_request: Callable[[str], None] | None = None) -> Iterator:
    """A headless Chromium page at 1400 x 900 on `url`, once the robot is drawn; `on_request` sees every URL the
    page asks for."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw, tempfile.TemporaryDirectory() as profile:
        browser = pw.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, args=ARGS, headless=True, viewport={"width": 1400, "height": 900}
        )
        try:
            page = browser.new_page()
            page.set_default_timeout(90_000)  # a loaded machine draws at a few frames per second
            if on_request is not None:
                page.on("request", lambda r: on_request(r.url))
            page.goto(url, timeout=30_000)
            page.wait_for_function(f"() => ({TRUNK_POSITION_JS})() !== null", timeout=30_000)
            yield page
        finally:
            browser.close()


def press_until(page, key: str, predicate, timeout_s: float = 90.0) -> None:
    """Press `key` every half second until `predicate()`. The first presses may come before the page has
    registered its hotkeys, and on a loaded machine that takes up to a minute; a widget that took the focus
    would swallow the key, so each press goes to the page itself."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        page.evaluate("() => document.activeElement && document.activeElement.blur()")
        page.keyboard.press(key)
        try:
            wait_until(predicate, timeout_s=0.5, what=f"the effect of {key}")
            return
        except AssertionError:
            continue
    raise AssertionError(f"pressing {key} for {timeout_s} s had no effect")


def test_studio_in_a_real_browser():
    requests: list[str] = []
    with running_studio() as studio, studio_page(studio.url, on_request=requests.append) as page:
        session = studio.session
        # The trunk's scene node exists (studio_page waited for it) and moves: sitting down lowers it.
        z_standing = page.evaluate(TRUNK_POSITION_JS)[2]
        click(page.get_by_role("button", name="Sit down"))
        page.wait_for_function(f"() => ({TRUNK_POSITION_JS})()[2] < {z_standing - 0.01}", timeout=20_000)
        click(page.get_by_role("button", name="Stand up"))

        # The Adaptive (L1) toggle switches the controller of the running session.
        assert not session.controller.adaptive
        click(page.get_by_label("Adaptive (L1)"))
        wait_until(lambda: session.controller.adaptive, what="the adaptive controller to switch on")

        # Moving the Payload [kg] slider puts a load on the simulated robot.
        slider = row_of(page, "Payload [kg]").locator(".mantine-Slider-root")
        sim = session.robot
        assert isinstance(sim, MujocoRobot)
        for attempt in range(3):  # on a loaded machine the panel can still be settling: click where it is now
            slider.scroll_into_view_if_needed()
            box = slider.bounding_box()
            page.mouse.click(box["x"] + 0.4 * box["width"], box["y"] + box["height"] / 2)  # about 6 kg
            try:
                wait_until(lambda: sim.payload.current.mass_kg > 1.0, what="a payload on the robot")
                break
            except AssertionError:
                if attempt == 2:
                    raise
        assert sim.model.body_mass[sim.payload.body_id] > 1.0

        page.wait_for_function(
            "() => window.__viserMutable.nodeRefFromName['/trunk/payload']?.visible === true", timeout=20_000
        )
        page.mouse.move(500, 300)  # no tooltip in the screenshot
        page.get_by_text("Robot", exact=True).first.evaluate("e => e.scrollIntoView()")  # the top: E-STOP
        time.sleep(1.0)  # let the status and plots render
        (ROOT / "artifacts").mkdir(exist_ok=True)
        page.screenshot(path=str(ROOT / "artifacts" / "studio.png"))

        # W makes the commanded forward speed positive.
        page.evaluate("() => document.activeElement && document.activeElement.blur()")  # no input has focus
        press_until(page, "W", lambda: session.command.vx_mps > 0.0)
    hosts = {str(urlparse(u).hostname) for u in requests if urlparse(u).scheme in ("http", "https", "ws", "wss")}
    assert hosts == {"127.0.0.1"}, f"requests left the machine: {sorted(hosts)}"


CHARTS_JS = """() => Object.values(window.__viserTestpoints?.uplots ?? {}).map(({chart}) => {
  const xs = chart.data[0];
  let lo = Infinity, hi = -Infinity;
  for (let s = 1; s < chart.data.length; s++) {
    if (!chart.series[s].show) continue;
    for (const v of chart.data[s]) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  }
  return {title: chart.root.querySelector('.u-title')?.textContent ?? '', n: xs.length, x_first: xs[0],
          x_last: xs[xs.length - 1], x_min: chart.scales.x.min, x_max: chart.scales.x.max,
          y_min: chart.scales.y?.min, y_max: chart.scales.y?.max, data_lo: lo, data_hi: hi};
})"""

TITLES_JS = "() => [...document.querySelectorAll('.u-title')].map(e => e.textContent)"


def test_a_rebuilt_plot_shows_the_latest_window_and_a_flat_zero_has_soft_limits():
    """Every live plot's axes cover its data, the last 10 s (on a loaded browser viser's client used to
    leave the x window on the first seconds for good, see `ui.plots`), also after choosing other axes
    rebuilds the θ̂ chart and after a 3 s window is chosen; and the baseline's θ̂ (zero) is drawn on its soft
    limits ±0.5, not 0 to 100."""

    def charts(page) -> dict[str, dict]:
        return {c["title"]: c for c in page.evaluate(CHARTS_JS) if c["title"][:2] in ("η:", "θ̂", "u₂", "He")}

    def latest_shown(c: dict) -> bool:
        span = c["x_last"] - c["x_first"]
        return (
            c["n"] > 10
            and span >= 0.99 * WINDOW_S
            and None not in (c["x_min"], c["x_max"], c["y_min"], c["y_max"])
            and c["x_min"] <= c["x_first"] + 0.01 * span
            and c["x_max"] >= c["x_last"] - 0.01 * span
            and c["y_min"] <= c["data_lo"]
            and c["y_max"] >= c["data_hi"]
        )

    def all_latest() -> bool:
        shown = charts(page)
        return len(shown) == 4 and all(latest_shown(c) for c in shown.values())

    with running_studio() as studio, studio_page(studio.url) as page:
        session = studio.session
        try:
            wait_until(all_latest, timeout_s=60.0, what="four live plots")
        except AssertionError as err:
            raise AssertionError(f"{err}: {charts(page)}") from None
        theta = next(c for t, c in charts(page).items() if t.startswith("θ̂"))
        assert theta["y_min"] <= -0.5 and theta["y_max"] >= 0.5 and theta["y_max"] < 5.0, theta

        titles = page.evaluate(TITLES_JS)
        assert studio.plots is not None
        axes = next(p for p in studio.plots.plots if p.spec.title.startswith("θ̂")).axes_choice
        assert axes is not None
        axes.value = "x y z"  # type: ignore[misc]  # as the page's dropdown does: its callback rebuilds the chart
        rebuilt_at_s = session.stats().sim_time_s
        wait_until(
            lambda: session.stats().sim_time_s > rebuilt_at_s + 3.0,
            timeout_s=60.0,
            what="3 simulated seconds after the rebuild",
        )
        try:
            wait_until(all_latest, timeout_s=10.0, what="every plot showing its latest data")
        except AssertionError as err:
            raise AssertionError(f"{err}: {charts(page)}") from None
        assert page.evaluate(TITLES_JS) == titles  # the new chart took the old one's place

        studio.plots.window_slider.value = 3.0  # type: ignore[misc]  # as the page's slider does
        try:
            wait_until(
                lambda: (
                    all(
                        (c["x_first"], c["x_min"], c["x_max"]) == (-3.0, -3.0, 0.0) and c["y_min"] <= c["data_lo"]
                        for c in charts(page).values()
                    )
                    and len(charts(page)) == 4
                ),
                timeout_s=30.0,
                what="every plot on the 3 s window",
            )
        except AssertionError as err:
            raise AssertionError(f"{err}: {charts(page)}") from None
