// Surveyless front-end glue. htmx sends the CSRF header from <body hx-headers>.
(function () {
  "use strict";

  // Move focus to new content swapped into <main> so keyboard users follow along.
  document.addEventListener("htmx:afterSwap", function (ev) {
    if (ev.detail.target && ev.detail.target.id === "main") {
      ev.detail.target.focus();
    }
  });

  // --- plots: <figure data-plot> holding <div class="plot"> and a JSON spec --------------
  var DASH = [6, 4];
  // Steps of an axis that counts (results, bins' counts): whole numbers only, never 2.5.
  var WHOLE_INCRS = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000, 50000, 100000];

  function axis(label, whole, size) {
    var a = { label: label };
    if (size) { a.size = size; }
    if (whole) {
      a.incrs = WHOLE_INCRS;
      a.values = function (u, splits) { return splits.map(function (v) { return String(Math.round(v)); }); };
    }
    return a;
  }

  function plotWidth(el) {
    return Math.max(320, Math.floor(el.getBoundingClientRect().width || el.parentElement.clientWidth || 600));
  }

  function drawPlot(fig) {
    if (typeof uPlot === "undefined") { return; }
    var holder = fig.querySelector(".plot");
    var specNode = fig.querySelector("script[type='application/json']");
    if (!holder || !specNode) { return; }
    var spec = JSON.parse(specNode.textContent);
    holder.innerHTML = "";
    var series = [{ label: spec.x_label }];
    var data = [spec.x];
    spec.series.forEach(function (s) {
      series.push({ label: s.label, stroke: s.color || "#1f5f99", width: 2, dash: s.dash ? DASH : undefined,
                    points: { show: spec.x.length <= 80 } });
      data.push(s.values);
    });
    var opts = {
      title: spec.title,
      width: plotWidth(holder),
      height: 260,
      series: series,
      scales: { x: spec.log_x ? { time: false, distr: 3 } : { time: false } },
      axes: [axis(spec.x_label, spec.x_whole), axis(spec.y_label, spec.y_whole, 70)],
      legend: { live: true }
    };
    fig._uplot = new uPlot(opts, data, holder);
    fig.setAttribute("data-drawn", "true");
  }

  function drawPlots(root) {
    (root || document).querySelectorAll("figure[data-plot]").forEach(drawPlot);
  }

  // A failed request must not leave an old result looking current.
  document.addEventListener("htmx:responseError", function (ev) {
    var target = ev.detail.target;
    if (!target) { return; }
    var status = ev.detail.xhr ? ev.detail.xhr.status : "?";
    var box = document.createElement("div");
    box.className = "alert";
    box.setAttribute("role", "alert");
    box.textContent = "The server could not answer (status " + status + "). The result shown may be out of date; try again.";
    target.prepend(box);
  });
  document.addEventListener("htmx:sendError", function (ev) {
    var target = ev.detail.target;
    if (!target) { return; }
    var box = document.createElement("div");
    box.className = "alert";
    box.setAttribute("role", "alert");
    box.textContent = "The server cannot be reached. The result shown may be out of date.";
    target.prepend(box);
  });
  document.addEventListener("click", function (ev) {  // the report's Print button (no inline handler: CSP)
    if (ev.target.closest && ev.target.closest("[data-print]")) { window.print(); }
  });
  document.addEventListener("DOMContentLoaded", function () { drawPlots(document); });
  document.addEventListener("htmx:afterSettle", function (ev) { drawPlots(ev.detail.target); });
  var resizeTimer = null;
  window.addEventListener("resize", function () {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(function () {
      document.querySelectorAll("figure[data-plot]").forEach(function (fig) {
        if (fig._uplot) { fig._uplot.setSize({ width: plotWidth(fig.querySelector(".plot")), height: 260 }); }
      });
    }, 150);
  });
})();
