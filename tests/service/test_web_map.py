"""The dispatcher's map served by ``skyroute serve`` at ``/``, driven in headless Chromium."""

from __future__ import annotations

import re
import time
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import httpx
import pytest

from .support import Server, auth, make_tokens

RELEASE_S = 4_102_473_600.0
"""2100-01-01T08:00:00Z: a booking this far ahead has not started, so it may be cancelled."""
LEAD_TIME_S = 600.0
"""``skyroute serve --lead-time``'s default [s]."""
BODY = {
    "source": "S01",
    "destination": "S36",
    "payload_kg": 0.5,
    "release_s": RELEASE_S,
    "planner": "optimal",
    "charging": "full",
}


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Server, dict[str, str]]]:
    tmp = tmp_path_factory.mktemp("map")
    url = f"sqlite:///{tmp / 'map.db'}"
    tokens = make_tokens(url, {"alpha": False, "beta": False})
    server = Server(
        url, Path("sydney-cbd"), workers=1, extra=("--wind-speed", "6", "--wind-from", "45")
    ).start(tmp / "server.log")
    try:
        yield server, tokens
    finally:
        server.stop()


def _page(browser: Any, server: Server, width: int = 1280, height: int = 800) -> Any:
    page = browser.new_page(viewport={"width": width, "height": height})
    page.errors = []
    page.outside = []

    def route(r: Any) -> None:
        if r.request.url.startswith(server.url):
            r.continue_()
        else:
            page.outside.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    return page


def _login(page: Any, server: Server, token: str) -> None:
    page.goto(server.url + "/")
    page.fill("#token", token)
    page.click("#token-save")


def test_page_loads_with_one_marker_per_station(browser: Any, served: Any) -> None:
    server, _ = served
    page = _page(browser, server)
    page.goto(server.url + "/")
    page.wait_for_selector("[data-station-id]")
    ids = page.eval_on_selector_all("[data-station-id]", "es => es.map(e => e.dataset.stationId)")
    net = httpx.get(server.url + "/v1/health").json()
    assert net["status"] == "ok"
    assert sorted(ids) == [f"S{i:02d}" for i in range(1, 37)]
    assert "from 45°" in page.locator("[data-testid=wind]").inner_text()
    assert page.locator("path.leaflet-interactive").count() >= 7  # the no-fly zones
    assert page.errors == []
    assert page.outside == []  # the map library is served by the service itself: no CDN
    page.close()


def test_bad_token_shows_a_message_not_a_blank_page(browser: Any, served: Any) -> None:
    server, _ = served
    page = _page(browser, server)
    _login(page, server, "not-a-token")
    page.click("[data-testid=plan-button]")
    msg = page.locator("[data-testid=message]")
    msg.wait_for(state="visible")
    page.wait_for_function("document.querySelector('[data-testid=message]').textContent.includes('401')")
    assert "token" in msg.inner_text().lower()
    assert page.locator("[data-station-id]").count() == 36
    assert page.errors == []
    page.close()


def test_shared_link_draws_the_apis_plan(browser: Any, served: Any) -> None:
    server, tokens = served
    page = _page(browser, server)
    _show_plan(page, server, tokens["alpha"])
    api = httpx.post(server.url + "/v1/plans", json=BODY, headers=auth(tokens["alpha"])).json()
    assert api["status"] == "delivered"
    rows = page.locator("[data-testid=plan-legs] tbody tr")
    assert rows.count() == len(api["legs"])
    for i, leg in enumerate(api["legs"]):
        row = rows.nth(i)
        assert row.get_attribute("data-kind") == leg["kind"]
        name = row.locator("td").first.inner_text()
        assert name == (f"{leg['from']} → {leg['to']}" if leg["kind"] == "flight"
                        else f"stop {leg['station']}")
    summary = page.locator("[data-testid=plan-summary]").inner_text()
    assert " → ".join(api["route"]) in summary
    assert page.locator("[data-testid=plan-stop]").count() == api["stops"]
    assert page.errors == []
    page.close()


def test_booking_from_the_page_and_cancelling_frees_its_pads(
    browser: Any, served: Any
) -> None:
    server, tokens = served
    token = tokens["beta"]
    page = _page(browser, server)
    _show_plan(page, server, token)
    page.click("[data-testid=book-button]")
    page.wait_for_selector("[data-testid=bookings] li.booked")
    booking_ids = page.eval_on_selector_all(
        "[data-testid=bookings] li", "es => es.map(e => e.dataset.bookingId)"
    )
    api = httpx.get(server.url + "/v1/bookings", headers=auth(token)).json()
    assert [b["id"] for b in api] == booking_ids
    (booking,) = api
    assert booking["status"] == "booked"
    assert booking["reservations"], "a route across the network stops to recharge"
    stop = booking["reservations"][0]
    # the station's pad timeline shows the reservation as the caller's own (the stop's badge
    # covers its station: clicking it shows the station)
    page.click(f"[data-stop-station={stop['station']}]")
    busy = page.locator(f"#pad-timeline[data-station-id={stop['station']}] [data-testid=pad-busy]")
    busy.first.wait_for()
    mine = [busy.nth(i).get_attribute("data-mine") for i in range(busy.count())]
    assert "true" in mine
    starts = {float(busy.nth(i).get_attribute("data-start")) for i in range(busy.count())}
    assert any(abs(s - stop["start_s"]) < 1e-3 for s in starts)
    # cancel from the page: the API reports it cancelled and the timeline no longer shows it
    page.click("[data-testid=cancel-booking]")
    page.wait_for_selector("[data-testid=bookings] li.cancelled")
    after = httpx.get(f"{server.url}/v1/bookings/{booking['id']}", headers=auth(token)).json()
    assert after["status"] == "cancelled"
    page.wait_for_function(
        "sel => !Array.from(document.querySelectorAll(sel)).some(e => e.dataset.mine === 'true')",
        arg="#pad-timeline [data-testid=pad-busy]",
    )
    live = httpx.get(
        server.url + "/v1/reservations",
        params={"station": stop["station"], "from_s": RELEASE_S - 3600, "to_s": RELEASE_S + 86400},
        headers=auth(token),
    ).json()
    assert not [r for r in live if r["mine"]]
    assert page.errors == []
    page.close()


def test_all_planners_compared(browser: Any, served: Any) -> None:
    server, tokens = served
    page = _page(browser, server)
    _login(page, server, tokens["alpha"])
    page.goto(f"{server.url}/?source=S01&destination=S20&payload_kg=0.5&planner=all"
              f"&release_s={RELEASE_S:.0f}")
    page.wait_for_selector("[data-testid=plan-compare] tbody tr")
    names = httpx.get(server.url + "/v1/network", headers=auth(tokens["alpha"])).json()["planners"]
    rows = page.locator("[data-testid=plan-compare] tbody tr")
    assert [rows.nth(i).get_attribute("data-planner") for i in range(rows.count())] == names
    routes = page.locator("path[data-testid^=plan-route-]")
    assert routes.count() == len(names)
    page.close()


def test_keyboard_and_labels(browser: Any, served: Any) -> None:
    server, _ = served
    page = _page(browser, server)
    page.goto(server.url + "/")
    unlabelled = page.evaluate(
        """() => Array.from(document.querySelectorAll('input, select'))
              .filter(e => !document.querySelector('label[for="' + e.id + '"]'))
              .map(e => e.id)"""
    )
    assert unlabelled == []
    page.focus("[data-station-id=S05]")
    page.keyboard.press("Enter")
    page.wait_for_selector("[data-testid=station-panel]:not([hidden])")
    assert re.match(r"S05 ", page.locator("#station-title").inner_text())
    page.close()


def test_legible_on_a_phone(browser: Any, served: Any) -> None:
    server, _ = served
    page = _page(browser, server, 390, 844)
    page.goto(server.url + "/")
    assert page.evaluate("document.documentElement.scrollWidth") <= 390
    assert page.locator("[data-testid=plan-button]").is_visible()
    page.close()


def test_default_release_is_the_lead_time_ahead_and_its_booking_cancels(
    browser: Any, served: Any
) -> None:
    server, tokens = served
    token = tokens["alpha"]
    page = _page(browser, server)
    before = time.time()
    _login(page, server, token)
    after = time.time()
    shown = page.input_value("#release")
    release = datetime.fromisoformat(shown).replace(tzinfo=UTC).timestamp()
    assert before + LEAD_TIME_S - 2 <= release <= after + LEAD_TIME_S + 1
    page.select_option("#source", "S01")
    page.select_option("#destination", "S20")
    page.click("[data-testid=plan-button]")
    page.wait_for_selector("[data-testid=plan-route]")
    page.click("[data-testid=book-button]")
    page.wait_for_selector("[data-testid=bookings] li.booked")
    booking_id = page.get_attribute("[data-testid=bookings] li.booked", "data-booking-id")
    item = f"[data-testid=bookings] li[data-booking-id='{booking_id}']"
    page.click(f"{item} [data-testid=cancel-booking]")
    page.wait_for_selector(f"[data-testid=bookings] li.cancelled[data-booking-id='{booking_id}']")
    got = httpx.get(f"{server.url}/v1/bookings/{booking_id}", headers=auth(token)).json()
    assert got["status"] == "cancelled"
    assert page.errors == []
    page.close()


def test_calm_wind_is_drawn_as_calm(browser: Any, tmp_path: Path) -> None:
    from skyroute.io.geojson import load_network
    from skyroute.web.page import map_data, render_page

    net = load_network("sydney-cbd")
    for wind, calm in (((0.0, 0.0), True), ((0.02, 90.0), True), ((3.0, 90.0), False)):
        html = render_page(map_data(net, planners=["optimal"], wind=wind), mode="standalone")
        path = tmp_path / "map.html"
        path.write_text(html, encoding="utf-8")
        page = browser.new_page()
        page.goto(path.as_uri())
        box = page.locator("[data-testid=wind]")
        box.wait_for()
        text = box.inner_text()
        assert ("calm" in text) == calm, text
        assert ("m/s" in text) != calm, text
        assert page.locator("[data-testid=wind-arrow]").count() == (0 if calm else 1)
        page.close()


def test_api_docs_work_with_no_network(browser: Any, served: Any) -> None:
    server, _ = served
    page = _page(browser, server)
    page.goto(server.url + "/docs")
    page.wait_for_selector(".swagger-ui .opblock-tag")
    tags = page.eval_on_selector_all(
        ".swagger-ui .opblock-tag", "es => es.map(e => e.dataset.tag || e.textContent)"
    )
    assert any("bookings" in t for t in tags)
    assert page.locator(".opblock-summary-path").count() >= 8
    assert page.outside == []  # every file came from the service itself
    assert page.errors == []
    page.close()


def _clock(t: float) -> str:
    return datetime.fromtimestamp(t, UTC).strftime("%H:%M:%S")


def _show_plan(page: Any, server: Server, token: str, destination: str = "S36") -> None:
    _login(page, server, token)
    page.goto(
        f"{server.url}/?source=S01&destination={destination}&payload_kg=0.5&planner=optimal"
        f"&release_s={RELEASE_S:.0f}"
    )
    page.wait_for_selector("[data-testid=plan-route]")


def test_stops_are_drawn_above_stations_apart_from_flown_over_ones(
    browser: Any, served: Any
) -> None:
    server, tokens = served
    page = _page(browser, server)
    _show_plan(page, server, tokens["alpha"])
    api = httpx.post(server.url + "/v1/plans", json=BODY, headers=auth(tokens["alpha"])).json()
    stops = [leg for leg in api["legs"] if leg["kind"] == "stop"]
    assert stops, "S01 to S36 stops to recharge"
    drawn = page.locator("[data-testid=plan-stop]")
    assert [drawn.nth(i).get_attribute("data-stop-station") for i in range(drawn.count())] == [
        leg["station"] for leg in stops
    ]
    stopped = {leg["station"] for leg in stops}
    over = [s for s in api["route"][1:-1] if s not in stopped]
    passes = page.locator("[data-testid=plan-pass]")
    assert sorted(
        passes.nth(i).get_attribute("data-pass-station") for i in range(passes.count())
    ) == sorted(over)
    for i, leg in enumerate(stops):
        stop = drawn.nth(i)
        box = stop.bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        on_top = page.evaluate(
            "([x, y]) => document.elementFromPoint(x, y)"
            ".closest('[data-testid=plan-stop]') !== null",
            [x, y],
        )
        assert on_top, f"stop at {leg['station']} is hidden under its station"
        stop.hover()
        tip = page.locator(".leaflet-tooltip", has_text=f"stop {i + 1} at {leg['station']}")
        tip.wait_for()
        text = tip.inner_text()
        assert f"arrive {_clock(leg['arrive_s'])}" in text
        assert f"depart {_clock(leg['depart_s'])}" in text
        assert "charge" in text
        assert ("wait" in text) if leg["wait_s"] > 0 else ("no wait" in text)
    assert page.errors == []
    page.close()


def test_stop_rows_read_arrival_then_departure(browser: Any, served: Any) -> None:
    server, tokens = served
    page = _page(browser, server)
    _show_plan(page, server, tokens["alpha"])
    api = httpx.post(server.url + "/v1/plans", json=BODY, headers=auth(tokens["alpha"])).json()
    rows = page.locator("[data-testid=plan-legs] tbody tr")
    for i, leg in enumerate(api["legs"]):
        cells = rows.nth(i).locator("td")
        first, then = (_clock(leg["depart_s"]), _clock(leg["arrive_s"]))
        if leg["kind"] == "stop":
            first, then = then, first
        assert (cells.nth(1).inner_text(), cells.nth(2).inner_text()) == (first, then)
    page.close()


def _fits(page: Any, selector: str) -> bool:
    return bool(
        page.evaluate(
            "sel => { const t = document.querySelector(sel); const box = t.closest('.scroll');"
            " return t.getBoundingClientRect().right <= box.getBoundingClientRect().right + 0.5"
            " && t.scrollWidth <= box.clientWidth + 0.5; }",
            selector,
        )
    )


def test_every_column_fits_at_1280_and_the_panel_resizes(browser: Any, served: Any) -> None:
    server, tokens = served
    page = _page(browser, server, 1280, 800)
    _show_plan(page, server, tokens["alpha"])
    assert _fits(page, "#legs")
    page.goto(
        f"{server.url}/?source=S01&destination=S20&payload_kg=0.5&planner=all"
        f"&release_s={RELEASE_S:.0f}"
    )
    page.wait_for_selector("[data-testid=plan-compare] tbody tr")
    assert _fits(page, "#compare")
    panel = page.locator("#panel")
    before = panel.bounding_box()["width"]
    page.focus("[data-testid=panel-resizer]")
    page.keyboard.press("ArrowLeft")
    assert panel.bounding_box()["width"] == pytest.approx(before + 40, abs=1)
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowRight")
    assert panel.bounding_box()["width"] == pytest.approx(before - 40, abs=1)
    page.close()


def test_on_a_phone_the_tables_scroll_sideways(browser: Any, served: Any) -> None:
    server, tokens = served
    page = _page(browser, server, 390, 844)
    _show_plan(page, server, tokens["alpha"])
    assert page.evaluate("document.documentElement.scrollWidth") <= 390
    scroller = page.locator("#legs").locator("xpath=..")
    assert scroller.evaluate("e => getComputedStyle(e).overflowX") == "auto"
    assert scroller.evaluate("e => e.scrollWidth > e.clientWidth")  # wider than the phone
    page.close()
