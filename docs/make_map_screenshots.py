"""Screenshots of the web map for the README: python docs/make_map_screenshots.py (repo root).

Starts ``skyroute serve`` on a free loopback port with a temporary SQLite database, creates a
token, plans and books in headless Chromium (Debian's package) and writes docs/img/map_*.png.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
from playwright.sync_api import sync_playwright

ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
OUT = Path(__file__).parent / "img"
CLI = [sys.executable, "-m", "skyroute.cli"]


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        db = f"sqlite:///{tmp}/map.db"
        token = subprocess.run([*CLI, "token", "create", "--db", db, "--operator", "demo"],
                               capture_output=True, text=True, check=True).stdout.strip()
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        url = f"http://127.0.0.1:{port}"
        server = subprocess.Popen([*CLI, "serve", "--db", db, "--port", str(port),
                                   "--distance-scale", "25", "--wind-speed", "6",
                                   "--wind-from", "45", "--background-utilisation", "0.3",
                                   "--log-level", "warning"])
        try:
            for _ in range(300):
                try:
                    if httpx.get(url + "/v1/health", timeout=1).status_code == 200:
                        break
                except httpx.TransportError:
                    time.sleep(0.3)
            with sync_playwright() as p:
                b = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
                page = b.new_page(viewport={"width": 1280, "height": 800})
                page.goto(url + "/")
                page.fill("#token", token)
                page.click("#token-save")
                release = int(time.time()) + 3600
                page.goto(f"{url}/?source=S01&destination=S36&payload_kg=0.5&planner=optimal"
                          f"&release_s={release}")
                page.wait_for_selector("[data-testid=plan-route]")
                page.click("[data-testid=book-button]")
                page.wait_for_selector("[data-testid=bookings] li.booked")
                stop = page.locator("[data-testid=plan-legs] tbody tr[data-kind=stop]").first
                station = stop.locator("td").first.inner_text().split()[-1]
                page.click(f"[data-stop-station={station}]")  # the stop's badge covers it
                page.wait_for_selector("#pad-timeline [data-testid=pad-busy]")
                page.hover(f"[data-stop-station={station}]")  # its tooltip: charge and wait
                page.wait_for_timeout(500)
                page.screenshot(path=str(OUT / "map_plan_booked.png"))
                page.goto(f"{url}/?source=S03&destination=S33&payload_kg=1&planner=all"
                          f"&release_s={release}")
                page.wait_for_selector("[data-testid=plan-compare] tbody tr")
                page.wait_for_timeout(500)
                page.screenshot(path=str(OUT / "map_all_planners.png"))
                phone = b.new_page(viewport={"width": 390, "height": 844})
                phone.goto(url + "/")
                phone.fill("#token", token)
                phone.click("#token-save")
                phone.goto(f"{url}/?source=S01&destination=S36&payload_kg=0.5&planner=optimal"
                           f"&release_s={release}")
                phone.wait_for_selector("[data-testid=plan-route]")
                phone.wait_for_timeout(500)
                phone.screenshot(path=str(OUT / "map_phone.png"))
                b.close()
        finally:
            server.terminate()
            server.wait(timeout=30)


if __name__ == "__main__":
    main()
