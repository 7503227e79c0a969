// Surveyless front-end glue. htmx sends the CSRF header from <body hx-headers>.
(function () {
  "use strict";
  // Move focus to new content swapped into <main> so keyboard users follow along.
  document.addEventListener("htmx:afterSwap", function (ev) {
    if (ev.detail.target && ev.detail.target.id === "main") {
      ev.detail.target.focus();
    }
  });
})();
