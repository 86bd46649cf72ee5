/* skyroute delivery map: the booked flights in time (GET /v1/airspace), service mode only.
 *
 * A window of time (by default now .. now + 1 h; its start and length are chosen in the page)
 * is read once from the API; a slider, or Play, picks a time t in it. At t the map draws every
 * booked leg in the air, depart_s <= t < arrive_s: its corridor (the segment from origin to
 * target), the caller's own in blue and other operators' in amber, and the drone on it at the
 * fraction x = (t - depart_s) / (arrive_s - depart_s) of the way from origin to target, as the
 * airspace model places it (docs/model.md, "Passing times": take-off, climb, descent and
 * landing are part of the leg's straight flight). Under the map a strip has one row per
 * corridor (both directions: origin < target above, the other direction below) and one bar per
 * leg, with t as a vertical line. Clicking the strip moves t there; clicking a bar also selects
 * its booking (another operator's leg carries no booking id: the leg alone is selected).
 * Times are seconds since the Unix epoch (UTC), as in the API.
 */
(function () {
  "use strict";

  var ROW_H = 16;      // strip row height [px]
  var LABEL_W = 70;    // strip row label column [px]
  var RIGHT = 8;       // strip right margin [px]
  var AXIS_H = 18;     // time axis height [px]
  var TICK_STEPS = [60, 120, 300, 600, 900, 1200, 1800, 3600, 7200, 10800, 21600, 43200, 86400];

  /**
   * The timeline of the booked flights, drawn on ``ctx.map`` and in the page's #airspace.
   *
   * ctx: {map, byId (station id -> {lat, lon}), api(method, path), token(), fmtClock(t),
   *       svgEl(tag, attrs), message(text), releaseS(), onSelect(bookingId | null)}.
   */
  function create(ctx) {
    var $ = function (id) { return document.getElementById(id); };
    var map = ctx.map;
    map.createPane("airspace").style.zIndex = 450;   // above routes (400), below markers (600)
    map.createPane("drones").style.zIndex = 660;     // above stations and plan stops
    var st = {
      from: 0, to: 1, t: 0, legs: [], rows: [], selected: null,
      shown: {}, playing: false, lastFrame: 0, width: 0, loaded: false, truncated: false
    };
    var LIMIT = 10000;

    // ---------------------------------------------------------------- pure parts
    function keyOf(leg, i) { return leg.booking_id ? "booking:" + leg.booking_id : "leg:" + i; }
    function inAir(leg, t) { return leg.depart_s <= t && t < leg.arrive_s; }
    function fraction(leg, t) {
      var d = leg.arrive_s - leg.depart_s;
      return d > 0 ? Math.max(0, Math.min(1, (t - leg.depart_s) / d)) : 0;
    }
    function position(leg, t) {
      var a = ctx.byId[leg.origin], b = ctx.byId[leg.target], x = fraction(leg, t);
      return [a.lat + x * (b.lat - a.lat), a.lon + x * (b.lon - a.lon)];
    }
    function corridorRows(legs) {
      var rows = [], byKey = {};
      legs.forEach(function (leg, i) {
        var lo = leg.origin < leg.target ? leg.origin : leg.target;
        var hi = leg.origin < leg.target ? leg.target : leg.origin;
        var key = lo + "|" + hi;
        if (!byKey[key]) { byKey[key] = { key: key, lo: lo, hi: hi, legs: [] }; rows.push(byKey[key]); }
        byKey[key].legs.push(i);
      });
      return rows;  // legs come by departure: rows by their first departure
    }
    function describe(leg) {
      return leg.origin + " → " + leg.target + " " + ctx.fmtClock(leg.depart_s) + "–" + ctx.fmtClock(leg.arrive_s) +
        (leg.mine ? " (yours, booking " + String(leg.booking_id || "").slice(0, 8) + ")" : " (another operator)");
    }

    // ---------------------------------------------------------------- the strip
    function x(t) {
      var w = st.width - RIGHT - LABEL_W;
      return LABEL_W + w * (Math.max(st.from, Math.min(st.to, t)) - st.from) / (st.to - st.from);
    }
    function drawAxis() {
      var svg = $("air-axis");
      svg.innerHTML = "";
      var W = st.width;
      svg.setAttribute("viewBox", "0 0 " + W + " " + AXIS_H);
      svg.setAttribute("width", W);
      svg.setAttribute("height", AXIS_H);
      var span = st.to - st.from, most = Math.max(2, Math.floor((W - LABEL_W - RIGHT) / 56));
      var step = TICK_STEPS.filter(function (s) { return span / s <= most; })[0] || span;
      for (var t = Math.ceil(st.from / step) * step; t <= st.to; t += step) {
        if (x(t) < LABEL_W + 14) { continue; }  // its label would run into the rows' labels
        svg.appendChild(ctx.svgEl("line", { x1: x(t), y1: AXIS_H - 5, x2: x(t), y2: AXIS_H, stroke: "#8c959f" }));
        var txt = ctx.svgEl("text", { x: x(t), y: AXIS_H - 7, "text-anchor": "middle", "font-size": 10, fill: "#59636e" });
        txt.textContent = ctx.fmtClock(t).slice(0, 5);
        svg.appendChild(txt);
      }
      svg.appendChild(ctx.svgEl("line", { "class": "air-cursor", x1: 0, y1: 0, x2: 0, y2: AXIS_H }));
    }
    function drawStrip() {
      var svg = $("air-strip");
      svg.innerHTML = "";
      var W = st.width, H = Math.max(1, st.rows.length) * ROW_H;
      svg.setAttribute("viewBox", "0 0 " + W + " " + H);
      svg.setAttribute("width", W);
      svg.setAttribute("height", H);
      st.rows.forEach(function (row, r) {
        var y = r * ROW_H;
        var g = ctx.svgEl("g", { "data-testid": "air-row", "data-corridor": row.lo + "-" + row.hi });
        g.appendChild(ctx.svgEl("rect", { x: LABEL_W, y: y + 1, width: W - RIGHT - LABEL_W, height: ROW_H - 2, fill: r % 2 ? "#f3f5f7" : "#eaeef2" }));
        var label = ctx.svgEl("text", { x: LABEL_W - 4, y: y + ROW_H - 4, "text-anchor": "end", "font-size": 10, fill: "#59636e" });
        label.textContent = row.lo + "–" + row.hi;
        var tip = ctx.svgEl("title");
        tip.textContent = "corridor " + row.lo + "–" + row.hi + ": " + row.lo + " → " + row.hi + " above, " + row.hi + " → " + row.lo + " below";
        label.appendChild(tip);
        g.appendChild(label);
        row.legs.forEach(function (i) {
          var leg = st.legs[i];
          var down = leg.origin > leg.target;
          var x0 = x(leg.depart_s), x1 = x(leg.arrive_s);
          var bar = ctx.svgEl("rect", {
            x: x0.toFixed(1), y: y + (down ? ROW_H / 2 : 2), width: Math.max(2, x1 - x0).toFixed(1), height: ROW_H / 2 - 2,
            "class": "air-bar " + (leg.mine ? "mine" : "other"), "data-testid": "air-bar", "data-leg": i,
            "data-origin": leg.origin, "data-target": leg.target, "data-depart": leg.depart_s, "data-arrive": leg.arrive_s,
            "data-mine": leg.mine ? "true" : "false", "data-key": keyOf(leg, i)
          });
          if (leg.booking_id) { bar.setAttribute("data-booking-id", leg.booking_id); }
          var t = ctx.svgEl("title");
          t.textContent = describe(leg);
          bar.appendChild(t);
          g.appendChild(bar);
        });
        svg.appendChild(g);
      });
      svg.appendChild(ctx.svgEl("line", { "class": "air-cursor", x1: 0, y1: 0, x2: 0, y2: H }));
      markSelected();
    }
    function drawTimeline() {
      st.width = Math.max(240, Math.floor($("air-rows").clientWidth));
      drawAxis();
      drawStrip();
      moveCursor();
    }
    function moveCursor() {
      var cx = x(st.t).toFixed(1);
      Array.prototype.forEach.call(document.querySelectorAll("#airspace .air-cursor"), function (line) {
        line.setAttribute("x1", cx);
        line.setAttribute("x2", cx);
      });
    }

    // ---------------------------------------------------------------- the map at t
    function showLeg(i) {
      var leg = st.legs[i], a = ctx.byId[leg.origin], b = ctx.byId[leg.target];
      var kind = leg.mine ? "mine" : "other";
      var line = L.polyline([[a.lat, a.lon], [b.lat, b.lon]], {
        pane: "airspace", color: leg.mine ? "#1f5fbf" : "#d97706", weight: 6, opacity: 0.9, className: "air-corridor " + kind
      }).addTo(map);
      var icon = L.divIcon({ className: "air-drone " + kind, iconSize: [14, 14] });
      var drone = L.marker(position(leg, st.t), { pane: "drones", icon: icon, keyboard: false, alt: "drone " + leg.origin + " → " + leg.target }).addTo(map);
      [[line.getElement(), "air-corridor"], [drone.getElement(), "air-drone"]].forEach(function (pair) {
        var e = pair[0];
        e.setAttribute("data-testid", pair[1]);
        e.setAttribute("data-leg", String(i));
        e.setAttribute("data-origin", leg.origin);
        e.setAttribute("data-target", leg.target);
        e.setAttribute("data-mine", leg.mine ? "true" : "false");
        if (leg.booking_id) { e.setAttribute("data-booking-id", leg.booking_id); }
      });
      line.bindTooltip(describe(leg), { sticky: true });
      drone.bindTooltip(describe(leg), { direction: "top", offset: [0, -8] });
      var pick = function () { select(keyOf(leg, i)); };
      line.on("click", pick);
      drone.on("click", pick);
      st.shown[i] = { line: line, drone: drone };
    }
    function hideLeg(i) {
      st.shown[i].line.remove();
      st.shown[i].drone.remove();
      delete st.shown[i];
    }
    function drawAt() {
      var t = st.t, n = 0;
      st.legs.forEach(function (leg, i) {
        var on = inAir(leg, t);
        if (on && !st.shown[i]) { showLeg(i); }
        if (!on && st.shown[i]) { hideLeg(i); }
        if (on) { st.shown[i].drone.setLatLng(position(leg, t)); n += 1; }
      });
      markSelected();
      return n;
    }

    // ---------------------------------------------------------------- time, status, selection
    function setTime(t) {
      st.t = Math.max(st.from, Math.min(st.to, t));
      var slider = $("air-time");
      if (Number(slider.value) !== Math.round(st.t)) { slider.value = String(Math.round(st.t)); }
      $("air-clock").textContent = ctx.fmtClock(st.t) + " UTC";
      var n = drawAt();
      moveCursor();
      status(n);
    }
    function status(inAirNow) {
      var box = $("air-status");
      if (!ctx.token()) { box.textContent = "Enter the API token above to see the booked flights."; return; }
      if (!st.loaded) { box.textContent = "Reading the booked flights…"; return; }
      var mine = st.legs.filter(function (l) { return l.mine; }).length;
      var text = st.legs.length + " booked leg" + (st.legs.length === 1 ? "" : "s") + " (" + mine + " yours) from " +
        ctx.fmtClock(st.from).slice(0, 5) + " to " + ctx.fmtClock(st.to).slice(0, 5) + " UTC" +
        (st.truncated ? " (the first " + LIMIT + " only)" : "") + "; " + inAirNow + " in the air at " + ctx.fmtClock(st.t) + ".";
      var sel = selectedLegs();
      if (sel.length) {
        var first = sel[0], last = sel[sel.length - 1];
        text += " Selected: " + (first.mine ? "your booking " + String(first.booking_id).slice(0, 8) : "another operator's leg") +
          ", " + sel.length + " leg" + (sel.length === 1 ? "" : "s") + " " + first.origin + " → " + last.target +
          ", in the air " + ctx.fmtClock(first.depart_s) + "–" + ctx.fmtClock(last.arrive_s) + ".";
      }
      box.textContent = text;
    }
    function selectedLegs() {
      return st.legs.filter(function (leg, i) { return st.selected !== null && keyOf(leg, i) === st.selected; });
    }
    function markSelected() {
      Array.prototype.forEach.call(document.querySelectorAll("#air-strip [data-testid=air-bar]"), function (bar) {
        bar.classList.toggle("selected", bar.getAttribute("data-key") === st.selected);
      });
      Object.keys(st.shown).forEach(function (i) {
        var on = keyOf(st.legs[i], Number(i)) === st.selected;
        st.shown[i].line.setStyle({ weight: on ? 10 : 6 });
        st.shown[i].line.getElement().classList.toggle("selected", on);
        st.shown[i].drone.getElement().classList.toggle("selected", on);
      });
    }
    function select(key) {
      st.selected = key;
      markSelected();
      status(Object.keys(st.shown).length);
      var legs = selectedLegs();
      if (ctx.onSelect) { ctx.onSelect(legs.length && legs[0].booking_id ? legs[0].booking_id : null); }
    }

    // ---------------------------------------------------------------- window and data
    function setWindow(from, span) {
      stop();
      st.from = Math.floor(from);
      st.to = st.from + Math.max(60, Math.round(span));
      $("air-from").value = new Date(st.from * 1000).toISOString().slice(0, 19);
      var slider = $("air-time");
      slider.min = String(st.from);
      slider.max = String(st.to);
      if (!(st.t >= st.from && st.t <= st.to)) { st.t = st.from; }
      return refresh();
    }
    function refresh() {
      if (!ctx.token()) { st.legs = []; st.loaded = false; rebuild(); return Promise.resolve(); }
      var from = st.from, to = st.to;
      return ctx.api("GET", "/v1/airspace?from_s=" + from + "&to_s=" + to + "&limit=" + LIMIT).then(function (legs) {
        if (from !== st.from || to !== st.to) { return; }  // the window changed meanwhile
        st.legs = legs || [];
        st.truncated = st.legs.length >= LIMIT;
        st.loaded = true;
        rebuild();
      }).catch(function (err) { ctx.message(err.message); });
    }
    function rebuild() {
      Object.keys(st.shown).forEach(function (i) { hideLeg(i); });
      st.rows = corridorRows(st.legs);
      if (st.selected !== null && !selectedLegs().length) { st.selected = null; }
      drawTimeline();
      setTime(st.t);
      var box = $("airspace");
      box.setAttribute("data-loaded", st.loaded ? "true" : "false");  // for scripts and tests
      box.setAttribute("data-from", String(st.from));
      box.setAttribute("data-to", String(st.to));
    }

    // ---------------------------------------------------------------- play
    function frame(now) {
      if (!st.playing) { return; }
      var dt = (now - st.lastFrame) / 1000;
      st.lastFrame = now;
      setTime(st.t + dt * Number($("air-speed").value));
      if (st.t >= st.to) { stop(); return; }
      window.requestAnimationFrame(frame);
    }
    function play() {
      if (st.t >= st.to) { setTime(st.from); }
      st.playing = true;
      $("air-play").textContent = "Pause";
      $("air-play").setAttribute("aria-pressed", "true");
      st.lastFrame = window.performance.now();
      window.requestAnimationFrame(frame);
    }
    function stop() {
      st.playing = false;
      $("air-play").textContent = "Play";
      $("air-play").setAttribute("aria-pressed", "false");
    }

    // ---------------------------------------------------------------- wiring
    $("air-time").addEventListener("input", function (e) { setTime(Number(e.target.value)); });
    $("air-time").addEventListener("keydown", function (e) {
      if (e.key === " ") { e.preventDefault(); if (st.playing) { stop(); } else { play(); } }
    });
    $("air-play").addEventListener("click", function () { if (st.playing) { stop(); } else { play(); } });
    function windowFromInputs() {
      var t = Date.parse($("air-from").value + "Z");
      if (isNaN(t)) { ctx.message("Window from: enter a date and time (UTC)."); return; }
      setWindow(t / 1000, Number($("air-span").value));
    }
    $("air-from").addEventListener("change", windowFromInputs);
    $("air-span").addEventListener("change", windowFromInputs);
    $("air-now").addEventListener("click", function () { st.t = Date.now() / 1000; setWindow(st.t, Number($("air-span").value)); });
    $("air-at-release").addEventListener("click", function () { st.t = ctx.releaseS(); setWindow(st.t, Number($("air-span").value)); });
    $("air-refresh").addEventListener("click", refresh);
    $("air-strip").addEventListener("click", function (ev) {
      var box = $("air-strip").getBoundingClientRect();
      var px = ev.clientX - box.left;
      if (px >= LABEL_W) {
        setTime(st.from + (st.to - st.from) * (px - LABEL_W) / (st.width - RIGHT - LABEL_W));
      }
      var key = ev.target.getAttribute && ev.target.getAttribute("data-key");
      if (key) { select(key); }
    });
    if (window.ResizeObserver) {
      new ResizeObserver(function () {
        if (Math.floor($("air-rows").clientWidth) !== st.width) { drawTimeline(); }
      }).observe($("air-rows"));
    }

    var now = Date.now() / 1000;
    st.t = now;
    setWindow(now, Number($("air-span").value));
    return {
      refresh: refresh,
      setWindow: setWindow,
      setTime: setTime,
      selectBooking: function (id) { select(id ? "booking:" + id : null); },
      state: st
    };
  }

  window.SkyrouteAirspace = { create: create };
})();
