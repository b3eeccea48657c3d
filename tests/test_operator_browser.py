"""The operator seat in a real headless Chromium: a browser that has not entered the passphrase (a spectator)
clicks Arm, holds the drive pad, presses W and clicks a gain slider, and changes nothing; entering the
passphrase makes it the operator, and then Arm and W work."""

from __future__ import annotations

import time

from studio_fixture import running_studio, wait_until
from test_ui_browser import click, press_until, row_of, studio_page

PASSPHRASE = "correct horse"


def test_a_spectator_in_chromium_changes_nothing_until_it_enters_the_passphrase():
    with running_studio(passphrase=PASSPHRASE) as studio, studio_page(studio.url) as page:
        session, gate = studio.session, studio.gate
        session.pause(True)  # held still: a robot left in damping for long sits down, and a fallen one takes no drive
        kp_z = session.params["pd.kp_z"]
        page.get_by_text("Spectator").first.wait_for()

        click(page.get_by_role("button", name="Arm", exact=True))
        pad = page.get_by_role("button", name="Forward (W)")
        pad.scroll_into_view_if_needed()
        box = pad.bounding_box()
        page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
        page.mouse.down()  # the pad drives while held
        time.sleep(1.5)
        page.mouse.up()
        for _ in range(3):
            page.evaluate("() => document.activeElement && document.activeElement.blur()")
            page.keyboard.press("W")
        click(page.get_by_text("PD gains K_P", exact=True))  # open the folder
        slider = row_of(page, "K_P z [1/s^2]").locator(".mantine-Slider-root")
        slider.scroll_into_view_if_needed()
        box = slider.bounding_box()
        page.mouse.click(box["x"] + 0.8 * box["width"], box["y"] + box["height"] / 2)
        page.get_by_text("refused").first.wait_for()  # the page says why nothing happened
        time.sleep(2.0)  # every refused change has been through the server
        assert not session.arming.armed and session.params["command.vx_mps"] == 0.0
        assert session.params["pd.kp_z"] == kp_z and session.controller.config.kp[2] == kp_z
        wait_until(lambda: studio.binder.handles["pd.kp_z"][0].value == kp_z, what="the slider put back")

        row_of(page, "Operator passphrase").locator("input").fill(PASSPHRASE)
        time.sleep(0.5)  # the typed text reaches the server before the click
        click(page.get_by_role("button", name="Take control"))
        wait_until(lambda: gate.operator is not None, timeout_s=30.0, what="the page to take control")
        page.get_by_text("Operator").first.wait_for()
        click(page.get_by_role("button", name="Arm", exact=True))
        wait_until(lambda: session.arming.armed, timeout_s=30.0, what="the operator's Arm")
        press_until(page, "W", lambda: session.params["command.vx_mps"] > 0.0)
