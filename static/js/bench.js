// Bench page: action feedback, the page's sequence, and the strip-chart playback.
// Uses only the vendored htmx and uPlot. Playback is driven by simulated time: the chart shows
// the samples whose sim time has been "played"; the fitted drift is the server's number, so it
// never depends on the playback speed.
(function () {
  "use strict";

  function isActionForm(ev) {
    // the element that made the request (htmx fires beforeSwap on the target, not on it)
    var d = ev.detail || {};
    var elt = (d.requestConfig && d.requestConfig.elt) || d.elt || ev.target;
    return elt && elt.closest && elt.closest("form.action-form");
  }

  // 409 (what must come first, or a stale page) is an answer to show next to the control,
  // not a failure: swap it like the 422 the page config already swaps.
  document.addEventListener("htmx:beforeSwap", function (ev) {
    if (isActionForm(ev) && ev.detail.xhr && ev.detail.xhr.status === 409) {
      ev.detail.shouldSwap = true;
      ev.detail.isError = false;
    }
  });

  // A new action clears the old messages.
  document.addEventListener("htmx:beforeRequest", function (ev) {
    if (!isActionForm(ev)) { return; }
    document.querySelectorAll(".action-feedback").forEach(function (box) { box.innerHTML = ""; });
  });

  // Every form sends the sequence the page shows, so acting on a bench changed elsewhere is
  // refused (409) instead of acting on a state nobody saw.
  function syncSequence() {
    var live = document.getElementById("bench-live");
    if (!live) { return; }
    var seq = live.getAttribute("data-sequence");
    document.querySelectorAll("input.expected-sequence").forEach(function (input) { input.value = seq; });
  }

  // --- strip chart ----------------------------------------------------------------------------

  function hms(seconds) {
    var s = Math.round(seconds);
    var h = Math.floor(s / 3600);
    var m = Math.floor((s % 3600) / 60);
    var r = s % 60;
    return h + ":" + (m < 10 ? "0" : "") + m + ":" + (r < 10 ? "0" : "") + r;
  }

  function countUpTo(times, t) {
    // number of samples with time <= t (times ascending)
    var lo = 0, hi = times.length;
    while (lo < hi) {
      var mid = (lo + hi) >> 1;
      if (times[mid] <= t) { lo = mid + 1; } else { hi = mid; }
    }
    return lo;
  }

  var TIME_STEPS_S = [1, 2, 5, 10, 15, 30, 60, 120, 300, 600, 900, 1800, 3600, 7200, 14400];

  function chartWidth(el) {
    return Math.max(300, Math.floor(el.getBoundingClientRect().width || 600));
  }

  function initStrip(fig) {
    if (fig._strip || typeof uPlot === "undefined") { return; }
    var specNode = fig.querySelector("script[type='application/json']");
    var holder = fig.querySelector(".strip-plot");
    if (!specNode || !holder) { return; }
    var spec = JSON.parse(specNode.textContent);
    var x = spec.time_s, y = spec.millivolts, duration = spec.duration_s;
    var lo = Math.min.apply(null, y), hi = Math.max.apply(null, y);
    var pad = Math.max((hi - lo) * 0.08, 1e-4);
    var progress = fig.querySelector("progress");
    var timeOut = fig.querySelector(".playback-time");
    var playBtn = fig.querySelector("[data-play]");
    var rateBtns = fig.querySelectorAll("[data-rate]");
    var state = { t: duration, rate: 1, playing: false, last: null };

    holder.innerHTML = "";
    var plot = new uPlot({
      title: spec.gyro + " gyro drift run — test point",
      width: chartWidth(holder),
      height: 280,
      series: [
        { label: "sim time", value: function (u, v) { return v == null ? "—" : hms(v); } },
        { label: "test point (mV)", stroke: "#1f5f99", width: 1.5, points: { show: false },
          value: function (u, v) { return v == null ? "—" : v.toFixed(4); } }
      ],
      scales: { x: { time: false, range: [0, duration] }, y: { range: [lo - pad, hi + pad] } },
      axes: [
        { label: "sim time into the run (h:mm:ss)", space: 80, incrs: TIME_STEPS_S,
          values: function (u, vals) { return vals.map(hms); } },
        { label: "mV", size: 70 }
      ],
      legend: { live: true }
    }, [[], []], holder);

    function render() {
      var k = countUpTo(x, state.t);
      plot.setData([x.slice(0, k), y.slice(0, k)]);
      if (progress) { progress.value = state.t; }
      if (timeOut) { timeOut.textContent = hms(state.t) + " / " + hms(duration); }
      fig.setAttribute("data-played-s", String(state.t));
      fig.setAttribute("data-rate", String(state.rate));
      fig.setAttribute("data-playing", state.playing ? "true" : "false");
    }

    function setPlaying(on) {
      state.playing = on;
      state.last = null;
      if (playBtn) {
        playBtn.textContent = on ? "Pause" : (state.t >= duration ? "Replay" : "Play");
        playBtn.setAttribute("aria-pressed", on ? "true" : "false");
      }
      if (on) { requestAnimationFrame(frame); }
      render();
    }

    function frame(ts) {
      if (!state.playing) { return; }
      if (!document.body.contains(fig)) { state.playing = false; return; }
      if (state.last !== null) {
        var dt = Math.min((ts - state.last) / 1000, 0.25);  // a hidden tab does not jump ahead
        state.t = Math.min(duration, state.t + dt * state.rate);
      }
      state.last = ts;
      if (state.t >= duration) { setPlaying(false); return; }
      render();
      requestAnimationFrame(frame);
    }

    if (playBtn) {
      playBtn.addEventListener("click", function () {
        if (state.playing) { setPlaying(false); return; }
        if (state.t >= duration) { state.t = 0; }
        setPlaying(true);
      });
    }
    rateBtns.forEach(function (btn) {
      btn.addEventListener("click", function () {
        state.rate = Number(btn.getAttribute("data-rate")) || 1;
        rateBtns.forEach(function (b) { b.setAttribute("aria-pressed", b === btn ? "true" : "false"); });
        if (!state.playing && state.t < duration) { setPlaying(true); } else { render(); }
      });
    });
    var allBtn = fig.querySelector("[data-show-all]");
    if (allBtn) {
      allBtn.addEventListener("click", function () { state.t = duration; setPlaying(false); });
    }

    fig._strip = { plot: plot, holder: holder };
    fig.setAttribute("data-ready", "true");
    setPlaying(false);
  }

  function initAll() {
    syncSequence();
    document.querySelectorAll("figure[data-strip-chart]").forEach(initStrip);
  }

  document.addEventListener("DOMContentLoaded", initAll);
  document.addEventListener("htmx:afterSettle", initAll);

  var resizeTimer = null;
  window.addEventListener("resize", function () {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(function () {
      document.querySelectorAll("figure[data-strip-chart]").forEach(function (fig) {
        if (fig._strip) { fig._strip.plot.setSize({ width: chartWidth(fig._strip.holder), height: 280 }); }
      });
    }, 150);
  });
})();
