/* skyroute delivery map: stations, no-fly zones, segments, wind, plans, bookings, pad timelines.
 *
 * Two modes, chosen by the page's embedded data (script#skyroute-data):
 *   "service"    - served by `skyroute serve`: plans, books and cancels through the /v1 API
 *                  with the bearer token entered once in the page (kept in localStorage);
 *   "standalone" - written by `skyroute plan --html`: the plans are inlined, no server.
 * Times are seconds since the Unix epoch (UTC) as in the API. In service mode the booked
 * flights' timeline under the map is airspace.js (loaded before this file).
 */
(function () {
  "use strict";

  var COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"];
  var TOKEN_KEY = "skyroute-token";
  var data = JSON.parse(document.getElementById("skyroute-data").textContent);
  var net = data.network;
  var service = data.mode === "service";
  var byId = {};
  net.stations.forEach(function (s) { byId[s.id] = s; });

  var $ = function (id) { return document.getElementById(id); };
  var state = { plans: [], selected: 0, markers: {}, routeLayers: [], lastBody: null, idempotency: null };

  // ------------------------------------------------------------------ helpers
  function message(text, kind) {
    var box = $("message");
    if (!text) { box.hidden = true; box.textContent = ""; return; }
    box.textContent = text;
    box.className = kind === "info" ? "info" : "";
    box.hidden = false;
  }
  function fmtClock(t) {
    var d = new Date(t * 1000);
    return d.toISOString().slice(11, 19);
  }
  function fmtDuration(s) {
    if (!isFinite(s)) { return ""; }
    if (s < 60) { return s.toFixed(0) + " s"; }
    if (s < 3600) { return (s / 60).toFixed(1) + " min"; }
    return (s / 3600).toFixed(2) + " h";
  }
  function pct(x) { return (100 * x).toFixed(1); }
  function wh(j) { return (j / 3600).toFixed(1); }
  function el(tag, attrs, text) {
    var e = document.createElement(tag);
    Object.keys(attrs || {}).forEach(function (k) { e.setAttribute(k, attrs[k]); });
    if (text !== undefined) { e.textContent = text; }
    return e;
  }
  function svgEl(tag, attrs) {
    var e = document.createElementNS("http://www.w3.org/2000/svg", tag);
    Object.keys(attrs || {}).forEach(function (k) { e.setAttribute(k, attrs[k]); });
    return e;
  }
  function token() { return window.localStorage.getItem(TOKEN_KEY) || ""; }

  function api(method, path, body, extraHeaders) {
    var headers = { "Accept": "application/json" };
    if (token()) { headers["Authorization"] = "Bearer " + token(); }
    if (body !== undefined) { headers["Content-Type"] = "application/json"; }
    Object.keys(extraHeaders || {}).forEach(function (k) { headers[k] = extraHeaders[k]; });
    return fetch(path, { method: method, headers: headers, body: body === undefined ? undefined : JSON.stringify(body) })
      .then(function (resp) {
        return resp.text().then(function (text) {
          var json = null;
          try { json = text ? JSON.parse(text) : null; } catch (e) { json = null; }
          if (!resp.ok) {
            var err = new Error(describeError(resp.status, json, text));
            err.status = resp.status;
            throw err;
          }
          return json;
        });
      }, function () {
        throw new Error("The planning service cannot be reached: is `skyroute serve` running?");
      });
  }
  function describeError(status, json, text) {
    if (status === 401) { return "The token was refused (401): enter a valid API token above and save it."; }
    if (status === 403) { return "This token may not do that (403)."; }
    var detail = json && json.detail !== undefined ? json.detail : text;
    if (Array.isArray(detail)) {
      detail = detail.map(function (d) { return (d.loc ? d.loc.join(".") + ": " : "") + (d.msg || JSON.stringify(d)); }).join("; ");
    } else if (detail && typeof detail === "object") {
      detail = detail.reason || detail.message || JSON.stringify(detail);
    }
    return "Error " + status + ": " + (detail || "no details");
  }

  // ------------------------------------------------------------------ the map
  var map = L.map("map", { zoomSnap: 0.25, attributionControl: false, preferCanvas: false });
  // Plan stops and flown-over stations are drawn above the station markers (pane 600).
  map.createPane("stops").style.zIndex = 650;

  // The side panel's width: dragged with the separator, or set with its arrow keys.
  (function () {
    var grip = $("panel-resizer");
    var layout = grip.parentNode;
    function setWidth(px) {
      var w = Math.max(320, Math.min(px, window.innerWidth - 240));
      layout.style.setProperty("--panel-width", w + "px");
      grip.setAttribute("aria-valuenow", String(Math.round(w)));
      map.invalidateSize();
    }
    function width() { return $("panel").getBoundingClientRect().width; }
    grip.addEventListener("pointerdown", function (ev) {
      ev.preventDefault();
      grip.setPointerCapture(ev.pointerId);
      function move(e) { setWidth(window.innerWidth - e.clientX); }
      function up() { grip.removeEventListener("pointermove", move); grip.removeEventListener("pointerup", up); }
      grip.addEventListener("pointermove", move);
      grip.addEventListener("pointerup", up);
    });
    grip.addEventListener("keydown", function (ev) {
      if (ev.key === "ArrowLeft") { ev.preventDefault(); setWidth(width() + 40); }
      if (ev.key === "ArrowRight") { ev.preventDefault(); setWidth(width() - 40); }
    });
  })();
  // The map's box changes size when the panel is resized and when the timeline under it grows.
  if (window.ResizeObserver) { new ResizeObserver(function () { map.invalidateSize(); }).observe($("map")); }
  var bounds = L.latLngBounds(net.stations.map(function (s) { return [s.lat, s.lon]; }));
  map.fitBounds(bounds.pad(0.08));

  if (data.outlines) {
    L.geoJSON(data.outlines, { interactive: false, style: { color: "#9aa7b2", weight: 1, fillColor: "#c9d3db", fillOpacity: 0.5 } }).addTo(map);
  }
  L.geoJSON(net.no_fly_zones, {
    style: { color: "#b42318", weight: 1.5, fillColor: "#f04438", fillOpacity: 0.22 },
    onEachFeature: function (f, layer) {
      var p = f.properties || {};
      var band = "";
      if (p.lower_m !== null && p.lower_m !== undefined || p.upper_m !== null && p.upper_m !== undefined) {
        band = " (" + (p.lower_m !== null && p.lower_m !== undefined ? p.lower_m + " m " + p.lower_reference : "surface") + " to " +
          (p.upper_m !== null && p.upper_m !== undefined ? p.upper_m + " m " + p.upper_reference : "no upper limit") + ")";
      }
      layer.bindTooltip("No-fly zone: " + (p.name || "") + band);
    }
  }).addTo(map);

  var segments = L.layerGroup();
  (net.segments || []).forEach(function (pair) {
    var a = byId[pair[0]], b = byId[pair[1]];
    if (a && b && pair[0] < pair[1]) {
      L.polyline([[a.lat, a.lon], [b.lat, b.lon]], { color: "#607d8b", weight: 0.7, opacity: 0.55, interactive: false }).addTo(segments);
    }
  });
  $("show-segments").addEventListener("change", function (e) {
    if (e.target.checked) { segments.addTo(map); } else { segments.remove(); }
  });

  // Wind arrow: points where the air moves TO (from + 180 deg, clockwise from north).
  // Below 0.05 m/s (what one decimal shows as 0.0) the air is calm: a circle, no arrow.
  if (data.wind) {
    var Wind = L.Control.extend({
      onAdd: function () {
        var box = L.DomUtil.create("div", "wind");
        box.setAttribute("data-testid", "wind");
        var calm = !(Math.abs(Number(data.wind.speed_mps)) >= 0.05);
        var label = calm ? "Calm: no wind" : "Wind " + data.wind.speed_mps + " m/s from " + data.wind.from_deg + " degrees";
        var svg = svgEl("svg", { viewBox: "-30 -30 60 60", role: "img", "aria-label": label });
        if (calm) {
          svg.appendChild(svgEl("circle", { cx: 0, cy: 0, r: 14, fill: "none", stroke: "#16324f", "stroke-width": 4, "data-testid": "wind-calm" }));
        } else {
          var g = svgEl("g", { transform: "rotate(" + (data.wind.from_deg + 180) + ")", "data-testid": "wind-arrow" });
          g.appendChild(svgEl("line", { x1: 0, y1: 22, x2: 0, y2: -16, stroke: "#16324f", "stroke-width": 4 }));
          g.appendChild(svgEl("polygon", { points: "0,-26 -9,-12 9,-12", fill: "#16324f" }));
          svg.appendChild(g);
        }
        box.appendChild(svg);
        box.appendChild(document.createTextNode(calm ? "calm" : "wind " + Number(data.wind.speed_mps).toFixed(1) + " m/s from " + Math.round(data.wind.from_deg) + "°"));
        return box;
      }
    });
    new Wind({ position: "topright" }).addTo(map);
  }

  net.stations.forEach(function (s) {
    var size = 10 + 4 * Math.min(s.pads, 6);
    var icon = L.divIcon({ className: "station-icon" + (s.pads ? "" : " no-pads"), iconSize: [size, size] });
    var m = L.marker([s.lat, s.lon], { icon: icon, keyboard: false, title: s.id + " " + s.name + " (" + s.pads + " pads)", alt: s.id });
    m.addTo(map);
    var e = m.getElement();
    e.setAttribute("data-station-id", s.id);
    e.setAttribute("role", "button");
    e.setAttribute("aria-label", "Station " + s.id + ", " + s.name + ", " + s.pads + " pads");
    m.bindTooltip(s.id, { permanent: true, direction: "right", className: "station-label", offset: [size / 2, 0] });
    m.on("click", function () { stationClicked(s.id); });
    e.setAttribute("tabindex", "0");
    e.addEventListener("keydown", function (ev) {
      if (ev.key === "Enter" || ev.key === " ") { ev.preventDefault(); stationClicked(s.id); }
    });
    state.markers[s.id] = m;
  });

  // ------------------------------------------------------------------ the form
  function fillSelect(select, values, labels) {
    select.innerHTML = "";
    values.forEach(function (v, i) { select.appendChild(el("option", { value: v }, labels ? labels[i] : v)); });
  }
  var targets = net.stations.filter(function (s) { return s.pads > 0; });
  fillSelect($("source"), targets.map(function (s) { return s.id; }), targets.map(function (s) { return s.id + " " + s.name; }));
  fillSelect($("destination"), targets.map(function (s) { return s.id; }), targets.map(function (s) { return s.id + " " + s.name; }));
  if (targets.length > 1) { $("destination").selectedIndex = 1; }
  fillSelect($("planner"), (data.planners || ["optimal"]).concat(["all"]));
  $("planner").value = (data.planners || []).indexOf("optimal") >= 0 ? "optimal" : $("planner").options[0].value;
  $("net-name").textContent = net.name + " - " + net.stations.length + " stations, distance scale " + net.distance_scale;

  // The default release is the service's lead time after now: a booking released "now" would
  // have started (and could no longer be cancelled) by the time it is made.
  function defaultRelease() { return Math.floor(Date.now() / 1000 + (data.lead_time_s || 0)); }
  function releaseS() {
    var v = $("release").value;
    if (!v) { return defaultRelease(); }
    var t = Date.parse(v + "Z");
    return isNaN(t) ? defaultRelease() : t / 1000;
  }
  function setRelease(t) { $("release").value = new Date(t * 1000).toISOString().slice(0, 19); }
  setRelease(defaultRelease());

  function markEnds() {
    Object.keys(state.markers).forEach(function (id) {
      var e = state.markers[id].getElement();
      e.classList.toggle("source", id === $("source").value);
      e.classList.toggle("destination", id === $("destination").value);
    });
  }
  $("source").addEventListener("change", markEnds);
  $("destination").addEventListener("change", markEnds);
  markEnds();

  // Clicks on stations pick the source, then the destination; after that (or once a plan is
  // drawn) a click only shows the station and its pads. "Pick on map" starts picking again.
  var picking = "source";
  function stationClicked(id) {
    if (service && picking && byId[id].pads > 0) {
      $(picking).value = id;
      picking = picking === "source" ? "destination" : null;
      markEnds();
      message(picking ? "Source " + id + ": now click the destination." : "Destination " + id + ": press Plan.", "info");
    }
    showStation(id);
    $("station-panel").scrollIntoView({ block: "nearest" });
  }

  function body() {
    return {
      source: $("source").value,
      destination: $("destination").value,
      payload_kg: parseFloat($("payload").value),
      release_s: releaseS(),
      planner: $("planner").value,
      charging: $("charging").value
    };
  }

  // ------------------------------------------------------------------ drawing plans
  function clearRoutes() {
    state.routeLayers.forEach(function (l) { l.remove(); });
    state.routeLayers = [];
  }
  function drawRoute(plan, colour, testid) {
    var pts = (plan.route || []).map(function (id) { return [byId[id].lat, byId[id].lon]; });
    if (pts.length < 2) { return; }
    var line = L.polyline(pts, { color: colour, weight: 4, opacity: 0.85 }).addTo(map);
    line.getElement().setAttribute("data-testid", testid);
    line.getElement().setAttribute("data-planner", plan.planner);
    line.bindTooltip(plan.planner);
    state.routeLayers.push(line);
    // Where the drone lands (a stop: a square badge with its number, in the stops pane above
    // the station markers) and where it only flies over (a small ring on the route line).
    var stopAt = {};
    var n = 0;
    (plan.legs || []).forEach(function (leg) {
      if (leg.kind !== "stop") { return; }
      n += 1;
      stopAt[leg.station] = true;
      var s = byId[leg.station];
      var icon = L.divIcon({ className: "stop-icon", html: "<span>" + n + "</span>", iconSize: [22, 22] });
      var m = L.marker([s.lat, s.lon], { icon: icon, pane: "stops", keyboard: false, alt: "stop " + n + " at " + leg.station }).addTo(map);
      var e = m.getElement();
      e.style.borderColor = colour;
      e.setAttribute("data-testid", "plan-stop");
      e.setAttribute("data-stop-station", leg.station);
      m.bindTooltip(stopText(n, leg), { direction: "top", offset: [0, -12] });
      m.on("click", function () { stationClicked(leg.station); });  // it covers its station
      state.routeLayers.push(m);
    });
    (plan.route || []).slice(1, -1).forEach(function (id) {
      if (stopAt[id]) { return; }
      var s = byId[id];
      var c = L.circleMarker([s.lat, s.lon], { pane: "stops", radius: 4, color: colour, weight: 2, fillColor: "#fff", fillOpacity: 1 }).addTo(map);
      c.getElement().setAttribute("data-testid", "plan-pass");
      c.getElement().setAttribute("data-pass-station", id);
      c.bindTooltip("flown over " + id + " (no landing)");
      state.routeLayers.push(c);
    });
  }
  function stopText(n, leg) {
    var charge = fmtDuration(leg.charge_s) + (leg.soc_before !== undefined ? " (" + pct(leg.soc_before) + " → " + pct(leg.soc_after) + " %)" : "");
    var pad = leg.pad !== undefined && leg.pad !== null && leg.pad >= 0 ? ", pad " + leg.pad : "";
    var wait = leg.wait_s > 0 ? "wait " + fmtDuration(leg.wait_s) + " for a pad, " : "no wait, ";
    return "stop " + n + " at " + leg.station + ": arrive " + fmtClock(leg.arrive_s) + ", " + wait + "charge " + charge + pad + ", depart " + fmtClock(leg.depart_s);
  }
  function legRows(plan) {
    var tbody = $("legs").querySelector("tbody");
    tbody.innerHTML = "";
    var t0 = (plan.legs && plan.legs.length) ? (plan.release_s !== undefined ? plan.release_s : plan.legs[0].depart_s) : 0;
    (plan.legs || []).forEach(function (leg, i) {
      var tr = el("tr", { "data-leg": String(i), "data-kind": leg.kind });
      var name = leg.kind === "flight" ? leg.from + " → " + leg.to : "stop " + leg.station;
      var arrive = leg.arrive_s;
      var depart = leg.depart_s;
      var soc = leg.kind === "flight" ? pct(leg.soc_before) + " → " + pct(leg.soc_after)
        : (leg.soc_before !== undefined ? pct(leg.soc_before) + " → " + pct(leg.soc_after) : "");
      // start then end: a flight departs then arrives, a stop is arrived at then left
      var first = leg.kind === "flight" ? depart : arrive;
      var last = leg.kind === "flight" ? arrive : depart;
      [name,
       fmtClock(first),
       fmtClock(last),
       leg.kind === "flight" ? wh(leg.energy_j) : (leg.energy_j ? wh(leg.energy_j) : ""),
       soc,
       leg.kind === "stop" ? fmtDuration(leg.wait_s) : "",
       leg.kind === "stop" ? fmtDuration(leg.charge_s) : "",
       leg.kind === "stop" && leg.pad !== undefined && leg.pad !== null ? String(leg.pad) : ""
      ].forEach(function (v) { tr.appendChild(el("td", {}, v)); });
      tbody.appendChild(tr);
    });
    socChart(plan, t0);
  }
  function socChart(plan, t0) {
    var svg = $("soc-chart");
    svg.innerHTML = "";
    var pts = [];
    (plan.legs || []).forEach(function (leg) {
      if (leg.soc_before === undefined) { return; }
      if (leg.kind === "flight") {
        pts.push([leg.depart_s - t0, leg.soc_before], [leg.arrive_s - t0, leg.soc_after]);
      } else {
        pts.push([leg.arrive_s - t0, leg.soc_before]);
        if (leg.wait_s) { pts.push([leg.arrive_s + leg.wait_s - t0, leg.soc_before]); }
        pts.push([leg.depart_s - t0, leg.soc_after]);
      }
    });
    var W = 320, H = 120, L0 = 34, B = 18, T = 6, R = 8;
    svg.appendChild(svgEl("line", { x1: L0, y1: H - B, x2: W - R, y2: H - B, stroke: "#8c959f" }));
    svg.appendChild(svgEl("line", { x1: L0, y1: T, x2: L0, y2: H - B, stroke: "#8c959f" }));
    [0, 50, 100].forEach(function (p) {
      var y = H - B - (H - B - T) * p / 100;
      var txt = svgEl("text", { x: L0 - 4, y: y + 4, "text-anchor": "end", "font-size": 10, fill: "#59636e" });
      txt.textContent = p;
      svg.appendChild(txt);
    });
    if (!pts.length) { return; }
    var tmax = Math.max.apply(null, pts.map(function (p) { return p[0]; })) || 1;
    var xy = pts.map(function (p) {
      return (L0 + (W - R - L0) * p[0] / tmax).toFixed(1) + "," + (H - B - (H - B - T) * Math.max(0, Math.min(1, p[1]))).toFixed(1);
    });
    svg.appendChild(svgEl("polyline", { points: xy.join(" "), fill: "none", stroke: "#1f5fbf", "stroke-width": 2, "data-testid": "soc-line" }));
    var end = svgEl("text", { x: W - R, y: H - 4, "text-anchor": "end", "font-size": 10, fill: "#59636e" });
    end.textContent = fmtDuration(tmax);
    svg.appendChild(end);
  }
  function summary(plan) {
    if (plan.status !== "delivered") { return plan.planner + ": not delivered (" + (plan.reason || plan.status) + ")"; }
    var e = net.drone && net.drone.capacity_j ? " (" + (100 * plan.energy_j / net.drone.capacity_j).toFixed(0) + " % of a battery)" : "";
    return plan.planner + ": " + plan.route.join(" → ") + " in " + fmtDuration(plan.delivery_time_s) + ", " + wh(plan.energy_j) + " Wh" + e + ", " + plan.stops + " stop" + (plan.stops === 1 ? "" : "s") + (plan.proven_optimal === false ? " (not proven optimal)" : "");
  }
  function showPlans(plans) {
    state.plans = plans;
    clearRoutes();
    $("result").hidden = false;
    var compare = $("compare");
    var tbody = compare.querySelector("tbody");
    tbody.innerHTML = "";
    compare.hidden = plans.length < 2;
    plans.forEach(function (p, i) {
      var colour = COLOURS[i % COLOURS.length];
      drawRoute(p, colour, plans.length > 1 ? "plan-route-" + p.planner : "plan-route");
      var tr = el("tr", { "data-planner": p.planner, tabindex: "0" });
      var first = el("td");
      first.appendChild(el("span", { "class": "swatch", style: "background:" + colour }));
      first.appendChild(document.createTextNode(p.planner));
      tr.appendChild(first);
      var ok = p.status === "delivered";
      tr.appendChild(el("td", {}, ok ? "delivered" : (p.reason || p.status)));
      tr.appendChild(el("td", {}, ok ? fmtDuration(p.delivery_time_s) : ""));
      tr.appendChild(el("td", {}, ok && net.drone ? (100 * p.energy_j / net.drone.capacity_j).toFixed(1) : ""));
      tr.appendChild(el("td", {}, ok ? String(p.stops) : ""));
      var pick = function () { select(i); };
      tr.addEventListener("click", pick);
      tr.addEventListener("keydown", function (ev) { if (ev.key === "Enter") { pick(); } });
      tbody.appendChild(tr);
    });
    var best = 0;
    plans.forEach(function (p, i) {
      if (p.status === "delivered" && (plans[best].status !== "delivered" || p.delivery_time_s < plans[best].delivery_time_s)) { best = i; }
    });
    select(best);
  }
  function select(i) {
    state.selected = i;
    var plan = state.plans[i];
    Array.prototype.forEach.call($("compare").querySelectorAll("tbody tr"), function (tr, k) { tr.classList.toggle("selected", k === i); });
    $("result-title").textContent = state.plans.length > 1 ? "Plan (" + plan.planner + ")" : "Plan";
    $("result-summary").textContent = summary(plan);
    legRows(plan);
    $("book-button").disabled = !(service && plan.status === "delivered");
  }

  // ------------------------------------------------------------------ actions (service mode)
  function plan() {
    message("");
    var b = body();
    if (!(b.payload_kg >= 0)) { message("Payload: enter a number of kilograms >= 0."); return Promise.resolve(); }
    if (b.source === b.destination) { message("Choose a destination other than the source."); return Promise.resolve(); }
    if (!token()) { message("Enter the API token above (it is kept in this browser) to plan."); return Promise.resolve(); }
    var names = b.planner === "all" ? data.planners : [b.planner];
    $("plan-button").disabled = true;
    message("Planning…", "info");
    return Promise.all(names.map(function (name) {
      var one = Object.assign({}, b, { planner: name });
      return api("POST", "/v1/plans", one);
    })).then(function (plans) {
      message("");
      picking = null;
      state.lastBody = b;
      state.idempotency = (window.crypto && crypto.randomUUID) ? crypto.randomUUID() : String(Date.now()) + Math.random();
      showPlans(plans);
      shareLink(b, true);
    }).catch(function (err) {
      message(err.message);
    }).then(function () { $("plan-button").disabled = false; });
  }
  function book() {
    var plan = state.plans[state.selected];
    if (!plan || !state.lastBody) { return Promise.resolve(); }
    var b = Object.assign({}, state.lastBody, { planner: plan.planner });
    $("book-button").disabled = true;
    return api("POST", "/v1/bookings", b, { "Idempotency-Key": state.idempotency + "-" + plan.planner })
      .then(function (booking) {
        message("Booked " + booking.id + ": " + booking.reservations.length + " pad reservation(s).", "info");
        refreshBookings();
        if (state.station) { showStation(state.station); }
        if (air) { air.refresh(); }
      })
      .catch(function (err) { message(err.message); $("book-button").disabled = false; });
  }
  function refreshBookings() {
    if (!service || !token()) { return Promise.resolve(); }
    return api("GET", "/v1/bookings").then(function (list) {
      var ul = $("bookings");
      ul.innerHTML = "";
      (list || []).forEach(function (bk) {
        var li = el("li", { "data-booking-id": bk.id, "class": bk.status + (bk.id === state.airSelected ? " selected" : ""), tabindex: "0", title: "Show this booking's flights in the timeline" });
        li.addEventListener("click", function () { showBookingFlights(bk); });
        li.addEventListener("keydown", function (ev) { if (ev.key === "Enter" && ev.target === li) { showBookingFlights(bk); } });
        var p = bk.plan || {};
        li.appendChild(document.createTextNode(bk.id.slice(0, 8) + " " + (p.route ? p.route[0] + " → " + p.route[p.route.length - 1] : "") + " (" + bk.status + ", " + bk.reservations.length + " pads) "));
        if (bk.status === "booked") {
          var btn = el("button", { type: "button", "data-testid": "cancel-booking", "aria-label": "Cancel booking " + bk.id }, "Cancel");
          btn.addEventListener("click", function (ev) {
            ev.stopPropagation();
            api("DELETE", "/v1/bookings/" + encodeURIComponent(bk.id)).then(function () {
              message("Cancelled " + bk.id + "; its pads are free again.", "info");
              refreshBookings();
              if (state.station) { showStation(state.station); }
              if (air) { air.refresh(); }
            }).catch(function (err) { message(err.message); });
          });
          li.appendChild(btn);
        }
        ul.appendChild(li);
      });
    }).catch(function (err) { message(err.message); });
  }

  // ------------------------------------------------------------------ the booked flights in time
  var air = null;
  function bookingSelected(id) {
    state.airSelected = id;
    Array.prototype.forEach.call($("bookings").querySelectorAll("li"), function (li) {
      var on = li.getAttribute("data-booking-id") === id;
      li.classList.toggle("selected", on);
      // Shown by scrolling the side panel only (on a phone the page itself would scroll away
      // from the timeline the click was in).
      var panel = $("panel");
      if (on && panel.scrollHeight > panel.clientHeight) {
        var r = li.getBoundingClientRect(), p = panel.getBoundingClientRect();
        if (r.top < p.top || r.bottom > p.bottom) { panel.scrollTop += r.top - p.top - p.height / 2; }
      }
    });
  }
  // A booking clicked in the list: its flights, the window moved to them if they lie outside it.
  function showBookingFlights(bk) {
    if (!air) { return; }
    var flights = ((bk.plan || {}).legs || []).filter(function (l) { return l.kind === "flight"; });
    if (!flights.length || bk.status !== "booked") { air.selectBooking(null); return; }
    var first = flights[0].depart_s, last = flights[flights.length - 1].arrive_s;
    var st = air.state;
    var done = function () { air.setTime(st.t >= first && st.t < last ? st.t : first); air.selectBooking(bk.id); };
    if (first >= st.from && first < st.to) { done(); return; }
    st.t = first;
    air.setWindow(first - 60, st.to - st.from).then(done);
  }

  // ------------------------------------------------------------------ stations and pad timelines
  function showStation(id) {
    state.station = id;
    var s = byId[id];
    $("station-panel").hidden = false;
    $("station-title").textContent = s.id + " " + s.name + " - " + s.pads + " pad" + (s.pads === 1 ? "" : "s") + ", roof " + Math.round(s.altitude_m) + " m";
    if (!service) { return Promise.resolve(); }
    var from = releaseS() - 3600, to = releaseS() + 12 * 3600;
    var svg = $("pad-timeline");
    svg.innerHTML = "";
    svg.setAttribute("data-station-id", id);
    if (!token()) { $("timeline-caption").textContent = "Enter the API token to see the pads' reservations."; return Promise.resolve(); }
    return api("GET", "/v1/reservations?station=" + encodeURIComponent(id) + "&from_s=" + from + "&to_s=" + to).then(function (list) {
      drawTimeline(svg, s, list || [], from, to);
      $("timeline-caption").textContent = "Busy pads from " + fmtClock(from) + " to " + fmtClock(to) + " UTC (" + (list || []).length + " reservations; yours in blue)";
    }).catch(function (err) { message(err.message); });
  }
  function drawTimeline(svg, s, list, from, to) {
    var rows = Math.max(1, s.pads), rowH = 16, L0 = 40, R = 6, T = 4;
    var H = T + rows * rowH + 16, W = 320;
    svg.setAttribute("viewBox", "0 0 " + W + " " + H);
    for (var p = 0; p < rows; p++) {
      var y = T + p * rowH;
      svg.appendChild(svgEl("rect", { x: L0, y: y + 2, width: W - R - L0, height: rowH - 4, fill: "#eef1f4" }));
      var label = svgEl("text", { x: L0 - 4, y: y + rowH - 4, "text-anchor": "end", "font-size": 10, fill: "#59636e" });
      label.textContent = "pad " + p;
      svg.appendChild(label);
    }
    var x = function (t) { return L0 + (W - R - L0) * (Math.max(from, Math.min(to, t)) - from) / (to - from); };
    list.forEach(function (r) {
      var y = T + r.pad * rowH;
      svg.appendChild(svgEl("rect", {
        x: x(r.start_s).toFixed(1), y: y + 2, width: Math.max(1, x(r.end_s) - x(r.start_s)).toFixed(1), height: rowH - 4,
        fill: r.mine ? "#1f5fbf" : "#8c959f", "data-testid": "pad-busy", "data-pad": r.pad,
        "data-start": r.start_s, "data-end": r.end_s, "data-mine": r.mine ? "true" : "false"
      }));
    });
    for (var h = 0; h <= 12; h += 3) {
      var tx = x(from + 3600 + h * 3600);
      var tick = svgEl("text", { x: tx, y: H - 3, "text-anchor": "middle", "font-size": 9, fill: "#59636e" });
      tick.textContent = fmtClock(from + 3600 + h * 3600).slice(0, 5);
      svg.appendChild(tick);
    }
  }

  // ------------------------------------------------------------------ links
  function shareLink(b, replace) {
    var q = new URLSearchParams({ source: b.source, destination: b.destination, payload_kg: String(b.payload_kg), planner: b.planner, charging: b.charging, release_s: String(Math.round(b.release_s)) });
    var url = window.location.pathname + "?" + q.toString();
    if (replace) { window.history.replaceState(null, "", url); }
    return window.location.origin + url;
  }
  function fromLink() {
    var q = new URLSearchParams(window.location.search);
    if (!q.get("source") || !q.get("destination")) { return false; }
    if (byId[q.get("source")]) { $("source").value = q.get("source"); }
    if (byId[q.get("destination")]) { $("destination").value = q.get("destination"); }
    if (q.get("payload_kg")) { $("payload").value = q.get("payload_kg"); }
    if (q.get("planner")) { $("planner").value = q.get("planner"); }
    if (q.get("charging")) { $("charging").value = q.get("charging"); }
    if (q.get("release_s") && isFinite(Number(q.get("release_s")))) { setRelease(Number(q.get("release_s"))); }
    markEnds();
    return true;
  }

  // ------------------------------------------------------------------ start
  if (service) {
    $("token").value = token();
    $("token-form").addEventListener("submit", function (ev) {
      ev.preventDefault();
      window.localStorage.setItem(TOKEN_KEY, $("token").value.trim());
      message("Token saved in this browser.", "info");
      refreshBookings();
      if (air) { air.refresh(); }
    });
    $("plan-form").addEventListener("submit", function (ev) { ev.preventDefault(); plan(); });
    $("book-button").addEventListener("click", book);
    $("refresh-bookings").addEventListener("click", refreshBookings);
    $("link-button").addEventListener("click", function () {
      var link = shareLink(body(), true);
      if (navigator.clipboard) { navigator.clipboard.writeText(link).catch(function () {}); }
      message("Link: " + link, "info");
    });
    $("pick-button").addEventListener("click", function () {
      picking = "source";
      message("Click the source station on the map, then the destination.", "info");
    });
    $("set-source").addEventListener("click", function () { $("source").value = state.station; markEnds(); });
    $("set-destination").addEventListener("click", function () { $("destination").value = state.station; markEnds(); });
    air = window.SkyrouteAirspace.create({
      map: map, byId: byId, api: api, token: token, fmtClock: fmtClock, svgEl: svgEl,
      message: message, releaseS: releaseS, onSelect: bookingSelected
    });
    refreshBookings();
    if (fromLink()) { picking = null; plan(); }
  } else {
    Array.prototype.forEach.call(document.querySelectorAll(".service-only"), function (e) { e.hidden = true; });
    if (data.plans && data.plans.length) {
      $("source").value = data.plans[0].source;
      $("destination").value = data.plans[0].destination;
      markEnds();
      showPlans(data.plans);
    }
  }
  window.skyroute = { state: state, map: map, plan: plan, airspace: air };
})();
