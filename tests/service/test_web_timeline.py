"""The booked flights' timeline under the dispatcher's map, driven in headless Chromium.

Two operators book a head-on pair and a crossing pair of neighbour deliveries on the 3 x 3
grid through the API. The page's time slider is then set to times inside legs and between
them; what the map draws there is compared with positions computed here, by hand, from the
booked times (``GET /v1/airspace``) and the stations' coordinates (the network file this
module writes), never from the page's script.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import httpx
import pytest

from .support import Server, auth, make_tokens, write_grid_network

RELEASE_S = 4_102_473_600.0
"""2100-01-01T08:00:00Z: the head-on pair's release (far ahead: nothing has started)."""
CROSSING_S = RELEASE_S + 2400.0
"""The crossing pair's release [s since epoch]."""
WINDOW_FROM_S = RELEASE_S - 300.0
"""The timeline window the tests show: 07:55 to 09:55 UTC."""
WINDOW_SPAN_S = 7200
"""The window's length [s] (the page's "2 h")."""
TOLERANCE = 0.015
"""How far a drone may be from where it should be, as a fraction of its segment's length
(about 6 m of the grid's 400 m; one screen pixel is about 0.3 % of it here)."""


@dataclass
class Booked:
    """The running server, its tokens, the stations' (lon, lat) and the four bookings."""

    server: Server
    tokens: dict[str, str]
    lonlat: dict[str, tuple[float, float]]
    ids: dict[str, str]
    """``"S00S10"`` (source and destination) -> booking id."""


@pytest.fixture(scope="module")
def booked(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Booked]:
    tmp = tmp_path_factory.mktemp("timeline")
    # no island far away: the map is fitted to the grid, so a segment is hundreds of pixels
    network = write_grid_network(tmp / "grid.geojson", isolated=False)
    features = json.loads(network.read_text())["features"]
    lonlat = {
        f["properties"]["id"]: (float(f["geometry"]["coordinates"][0]),
                                float(f["geometry"]["coordinates"][1]))
        for f in features
    }
    url = f"sqlite:///{tmp / 'timeline.db'}"
    tokens = make_tokens(url, {"alpha": False, "beta": False})
    server = Server(url, network, workers=1).start(tmp / "server.log")
    try:
        ids = {}
        orders = [
            ("alpha", "S00", "S10", RELEASE_S), ("beta", "S10", "S00", RELEASE_S),  # head-on
            ("alpha", "S00", "S11", CROSSING_S), ("beta", "S10", "S01", CROSSING_S),  # crossing
        ]
        for operator, source, destination, release in orders:
            body = {"source": source, "destination": destination, "payload_kg": 0.5,
                    "release_s": release, "planner": "optimal"}
            resp = httpx.post(server.url + "/v1/bookings", json=body,
                              headers=auth(tokens[operator]), timeout=None)
            assert resp.status_code == 201, resp.text
            ids[source + destination] = resp.json()["id"]
        yield Booked(server, tokens, lonlat, ids)
    finally:
        server.stop()


def _airspace(b: Booked, operator: str) -> list[dict[str, Any]]:
    legs: list[dict[str, Any]] = httpx.get(
        b.server.url + "/v1/airspace",
        params={"from_s": WINDOW_FROM_S, "to_s": WINDOW_FROM_S + WINDOW_SPAN_S},
        headers=auth(b.tokens[operator]),
        timeout=None,
    ).json()
    return legs


def _legs_of(legs: list[dict[str, Any]], origin: str, target: str) -> dict[str, Any]:
    (leg,) = [g for g in legs if (g["origin"], g["target"]) == (origin, target)]
    return leg


def _open(browser: Any, b: Booked, operator: str, width: int = 1280, height: int = 800) -> Any:
    """The map, logged in, its timeline showing the test window (readiness waited for)."""
    page = browser.new_page(viewport={"width": width, "height": height})
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.errors = errors
    page.goto(b.server.url + "/")
    page.fill("#token", b.tokens[operator])
    page.click("#token-save")
    page.select_option("#air-span", str(WINDOW_SPAN_S))
    start = datetime.fromtimestamp(WINDOW_FROM_S, UTC).strftime("%Y-%m-%dT%H:%M:%S")
    page.fill("#air-from", start)
    page.wait_for_selector(
        f"#airspace[data-loaded=true][data-from='{WINDOW_FROM_S:.0f}']"
        f"[data-to='{WINDOW_FROM_S + WINDOW_SPAN_S:.0f}']"
    )
    return page


def _at(page: Any, t: float) -> None:
    """Move the slider to ``t`` (a whole second: its step) as a drag does: set its value,
    fire ``input``."""
    assert t == int(t), f"the slider moves by whole seconds, not to {t}"
    t = int(t)
    page.eval_on_selector(
        "[data-testid=air-time]",
        "(e, t) => { e.value = String(t); e.dispatchEvent(new Event('input', {bubbles: true})); }",
        t,
    )
    page.wait_for_function(
        "t => document.querySelector('[data-testid=air-time]').value === String(t)", arg=t
    )


def _drawn(page: Any) -> list[tuple[str, str, str]]:
    """The drawn corridors: (origin, target, "true" for the caller's own or "false")."""
    return sorted(
        tuple(c)
        for c in page.eval_on_selector_all(
            "path[data-testid=air-corridor]",
            "es => es.map(e => [e.dataset.origin, e.dataset.target, e.dataset.mine])",
        )
    )


def _drone_lonlat(page: Any, origin: str, target: str) -> tuple[float, float]:
    """Where the drone of the leg origin -> target is drawn: its marker's centre on screen,
    turned into (lon, lat) by the map library's own projection."""
    sel = f"[data-testid=air-drone][data-origin={origin}][data-target={target}]"
    box = page.locator(sel).bounding_box()
    lat, lon = page.evaluate(
        "([x, y]) => { const m = window.skyroute.map, r = m.getContainer().getBoundingClientRect();"
        " const ll = m.containerPointToLatLng([x - r.left, y - r.top]); return [ll.lat, ll.lng]; }",
        [box["x"] + box["width"] / 2, box["y"] + box["height"] / 2],
    )
    return float(lon), float(lat)


def _expected(b: Booked, leg: dict[str, Any], t: float) -> tuple[float, float]:
    """The fraction (t - depart) / (arrive - depart) of the way from origin to target."""
    f = (t - leg["depart_s"]) / (leg["arrive_s"] - leg["depart_s"])
    (ax, ay), (bx, by) = b.lonlat[leg["origin"]], b.lonlat[leg["target"]]
    return ax + f * (bx - ax), ay + f * (by - ay)


def _assert_drone_at(page: Any, b: Booked, leg: dict[str, Any], t: float) -> None:
    want = _expected(b, leg, t)
    got = _drone_lonlat(page, leg["origin"], leg["target"])
    (ax, ay), (bx, by) = b.lonlat[leg["origin"]], b.lonlat[leg["target"]]
    length = math.hypot(bx - ax, by - ay)
    off = math.hypot(got[0] - want[0], got[1] - want[1]) / length
    assert off <= TOLERANCE, f"drone of {leg['origin']}->{leg['target']} at t={t}: {got}, " \
        f"expected {want} ({off:.1%} of the segment away)"


def test_the_api_lists_the_four_bookings_legs(booked: Booked) -> None:
    legs = _airspace(booked, "alpha")
    assert len(legs) == 4, legs  # neighbours: one leg each
    mine = {(g["origin"], g["target"]) for g in legs if g["mine"]}
    assert mine == {("S00", "S10"), ("S00", "S11")}
    first, second = _legs_of(legs, "S00", "S10"), _legs_of(legs, "S10", "S00")
    assert second["depart_s"] >= first["arrive_s"]  # head-on: the second waited on the ground


def test_the_slider_draws_each_leg_in_the_air_and_its_drone_between_its_stations(
    browser: Any, booked: Booked
) -> None:
    legs = _airspace(booked, "alpha")
    page = _open(browser, booked, "alpha")
    assert page.locator("[data-testid=air-bar]").count() == len(legs)
    out, back = _legs_of(legs, "S00", "S10"), _legs_of(legs, "S10", "S00")
    # a quarter of the way along the first head-on leg: only it is in the air (the second
    # waits on the ground), drawn as the caller's own, its drone a quarter of the way out
    for leg, mine in ((out, "true"), (back, "false")):
        t = math.ceil(leg["depart_s"] + 0.25 * (leg["arrive_s"] - leg["depart_s"]))
        _at(page, t)
        assert _drawn(page) == [(leg["origin"], leg["target"], mine)]
        assert page.locator("[data-testid=air-drone]").count() == 1
        _assert_drone_at(page, booked, leg, t)
        corridor = page.locator("path[data-testid=air-corridor]")
        assert ("mine" if mine == "true" else "other") in (corridor.get_attribute("class") or "")
        # the corridor is the segment between the two stations' markers
        box = corridor.bounding_box()
        ends = [page.locator(f"[data-station-id={s}]").bounding_box()
                for s in (leg["origin"], leg["target"])]
        centres = [(e["x"] + e["width"] / 2, e["y"] + e["height"] / 2) for e in ends]
        assert box["x"] == pytest.approx(min(c[0] for c in centres), abs=5)
        assert box["x"] + box["width"] == pytest.approx(max(c[0] for c in centres), abs=5)
    # between the head-on legs (the second leaves a headway after the first lands), before
    # every flight and after the last: nothing in the air, nothing drawn
    gap = math.ceil(out["arrive_s"]) + 1
    assert gap < back["depart_s"]
    for t in (gap, WINDOW_FROM_S + 60, math.ceil(max(g["arrive_s"] for g in legs)) + 60):
        _at(page, t)
        assert _drawn(page) == []
        assert page.locator("[data-testid=air-drone]").count() == 0
    # the crossing pair in the air together: two corridors, each drone on its own
    one, two = _legs_of(legs, "S00", "S11"), _legs_of(legs, "S10", "S01")
    t = math.ceil(max(one["depart_s"], two["depart_s"]) + 30)
    assert t < min(one["arrive_s"], two["arrive_s"])
    _at(page, t)
    assert _drawn(page) == [("S00", "S11", "true"), ("S10", "S01", "false")]
    _assert_drone_at(page, booked, one, t)
    _assert_drone_at(page, booked, two, t)
    assert page.errors == []
    page.close()


def test_clicking_a_bar_selects_its_booking(browser: Any, booked: Booked) -> None:
    legs = _airspace(booked, "alpha")
    page = _open(browser, booked, "alpha")
    page.wait_for_selector("[data-testid=bookings] li.booked")
    booking = booked.ids["S00S11"]
    bar = page.locator(f"[data-testid=air-bar][data-booking-id='{booking}']")
    bar.click()
    page.wait_for_selector(f"[data-testid=air-bar].selected[data-booking-id='{booking}']")
    assert page.locator("[data-testid=air-bar].selected").count() == 1
    # the booking is marked in the caller's list, and the time moved to the click: the
    # middle of the bar, so that leg is in the air and drawn as selected
    listed = page.locator(f"[data-testid=bookings] li.selected[data-booking-id='{booking}']")
    assert listed.count() == 1
    assert f"your booking {booking[:8]}" in page.locator("[data-testid=air-status]").inner_text()
    leg = _legs_of(legs, "S00", "S11")
    t = float(page.input_value("[data-testid=air-time]"))
    assert leg["depart_s"] <= t < leg["arrive_s"]
    drawn = page.locator(f"path[data-testid=air-corridor][data-booking-id='{booking}']")
    assert "selected" in (drawn.get_attribute("class") or "")
    # another operator's bar: its leg alone is selected, with no booking id shown
    other = page.locator("[data-testid=air-bar][data-origin=S10][data-target=S01]")
    assert other.get_attribute("data-booking-id") is None
    other.click()
    page.wait_for_selector("[data-testid=air-bar].selected[data-origin=S10][data-target=S01]")
    assert "another operator's leg" in page.locator("[data-testid=air-status]").inner_text()
    assert page.locator("[data-testid=bookings] li.selected").count() == 0
    # a booking clicked in the list selects its bars
    # (at its left edge: its text, not its Cancel button)
    page.click(f"[data-testid=bookings] li[data-booking-id='{booked.ids['S00S10']}']",
               position={"x": 4, "y": 4})
    page.wait_for_selector(
        f"[data-testid=air-bar].selected[data-booking-id='{booked.ids['S00S10']}']"
    )
    assert page.errors == []
    page.close()


def _frames(page: Any, n: int = 3) -> None:
    """Let the page draw ``n`` animation frames (what Play advances by)."""
    page.evaluate(
        "n => new Promise(done => { const next = k => k ? requestAnimationFrame(() => next(k - 1))"
        " : done(); next(n); })",
        n,
    )


def test_play_moves_the_time_and_pause_stops_it(browser: Any, booked: Booked) -> None:
    legs = _airspace(booked, "alpha")
    page = _open(browser, booked, "alpha")
    _at(page, int(RELEASE_S))
    page.select_option("#air-speed", "300")
    page.click("[data-testid=air-play]")
    assert page.get_attribute("[data-testid=air-play]", "aria-pressed") == "true"
    page.wait_for_function(
        f"() => Number(document.querySelector('[data-testid=air-time]').value) > {RELEASE_S + 5}"
    )
    page.click("[data-testid=air-play]")
    assert page.get_attribute("[data-testid=air-play]", "aria-pressed") == "false"
    t = float(page.input_value("[data-testid=air-time]"))
    _frames(page)
    assert float(page.input_value("[data-testid=air-time]")) == t  # paused: the time stays
    # what is drawn is what is in the air at the time Play stopped at (the slider shows whole
    # seconds; the page's own time may be up to half a second either side)
    flying = [g for g in legs if g["depart_s"] <= t - 0.5 and t + 0.5 < g["arrive_s"]]
    landed = [g for g in legs if g["arrive_s"] <= t - 0.5 or t + 0.5 < g["depart_s"]]
    drawn = {(o, d) for o, d, _ in _drawn(page)}
    assert {(g["origin"], g["target"]) for g in flying} <= drawn
    assert not drawn & {(g["origin"], g["target"]) for g in landed}
    assert page.errors == []
    page.close()


def test_the_timeline_fits_at_1280_follows_the_panel_and_fits_a_phone(
    browser: Any, booked: Booked
) -> None:
    page = _open(browser, booked, "alpha")
    strip = page.locator("[data-testid=air-strip]")
    assert strip.is_visible()
    assert page.evaluate("document.documentElement.scrollWidth") <= 1280

    def fits() -> bool:
        return bool(page.evaluate(
            "() => { const s = document.querySelector('#air-strip').getBoundingClientRect();"
            " const m = document.querySelector('#map').getBoundingClientRect();"
            " return s.left >= m.left - 0.5 && s.right <= m.right + 0.5; }"
        ))

    assert fits()
    before = strip.bounding_box()["width"]
    page.focus("[data-testid=panel-resizer]")
    page.keyboard.press("ArrowLeft")  # the panel 40 px wider: the map and strip narrower
    page.wait_for_function(f"() => document.querySelector('#air-strip').getBoundingClientRect()"
                           f".width < {before - 20}")
    assert fits()
    page.close()
    phone = _open(browser, booked, "alpha", 390, 844)
    assert phone.evaluate("document.documentElement.scrollWidth") <= 390
    assert phone.locator("[data-testid=air-time]").is_visible()
    assert phone.locator("[data-testid=air-strip]").is_visible()
    assert phone.locator("[data-testid=plan-button]").is_visible()
    # selecting a booking from the strip marks it in the list but leaves the page where it is
    phone.wait_for_selector("[data-testid=bookings] li.booked")
    booking = booked.ids["S00S10"]
    bar = phone.locator(f"[data-testid=air-bar][data-booking-id='{booking}']")
    bar.scroll_into_view_if_needed()
    before_y = phone.evaluate("window.scrollY")
    bar.click()
    phone.wait_for_selector(f"[data-testid=bookings] li.selected[data-booking-id='{booking}']")
    assert phone.evaluate("window.scrollY") == before_y
    assert phone.errors == []
    phone.close()
