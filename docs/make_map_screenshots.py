"""Screenshots of the web map for the README: python docs/make_map_screenshots.py (repo root).

Starts ``skyroute serve`` on a free loopback port with a temporary SQLite database, creates a
token, plans and books in headless Chromium (Debian's package) and writes docs/img/map_*.png.
For the booked flights' timeline (map_timeline.png) a second operator books deliveries
between neighbouring stations through the API first (seeded choice), so the map shows the
caller's flights and another operator's.
"""

from __future__ import annotations

import random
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
SEED = 7
"""Seed of the other operator's deliveries."""


def book_neighbours(url: str, token: str, release: int, n: int) -> None:
    """``n`` deliveries between neighbouring stations, released over 40 minutes from
    ``release`` (refused ones are skipped)."""
    headers = {"Authorization": f"Bearer {token}"}
    net = httpx.get(url + "/v1/network", headers=headers, timeout=None).json()
    pads = {s["id"] for s in net["stations"] if s["pads"]}
    pairs = sorted((a, b) for a, b in net["segments"] if a in pads and b in pads)
    rng = random.Random(SEED)
    for a, b in rng.sample(pairs, n):
        body = {"source": a, "destination": b, "payload_kg": 0.5,
                "release_s": release + rng.randrange(0, 2400)}
        httpx.post(url + "/v1/bookings", json=body, headers=headers, timeout=None)


def busiest(url: str, token: str, start: int, end: int) -> int:
    """The whole second in ``[start, end)`` with the most booked legs in the air."""
    legs = httpx.get(url + "/v1/airspace", params={"from_s": start, "to_s": end},
                     headers={"Authorization": f"Bearer {token}"}, timeout=None).json()
    return max(range(start, end, 10),
               key=lambda t: sum(g["depart_s"] <= t < g["arrive_s"] for g in legs))


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        db = f"sqlite:///{tmp}/map.db"
        token, other = (
            subprocess.run([*CLI, "token", "create", "--db", db, "--operator", name],
                           capture_output=True, text=True, check=True).stdout.strip()
            for name in ("demo", "harbour")
        )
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
                book_neighbours(url, other, release, 14)
                for source, destination in (("S05", "S12"), ("S20", "S08")):
                    httpx.post(url + "/v1/bookings", headers={"Authorization": f"Bearer {token}"},
                               json={"source": source, "destination": destination,
                                     "payload_kg": 0.5, "release_s": release + 600},
                               timeout=None)
                page.goto(url + "/")
                start = release - 300
                page.fill("#air-from", time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(start)))
                page.wait_for_selector(f"#airspace[data-loaded=true][data-from='{start}']")
                t = busiest(url, token, start, start + 3600)
                page.eval_on_selector("#air-time", "(e, t) => { e.value = String(t);"
                                      " e.dispatchEvent(new Event('input')); }", t)
                mine = page.locator("path[data-testid=air-corridor][data-mine=true]")
                if mine.count():
                    mine.first.click()  # selects that booking
                page.mouse.move(5, 790)
                page.wait_for_timeout(500)
                page.screenshot(path=str(OUT / "map_timeline.png"))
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
