"""The htmx pages. The routers are assembled in ``app.web.router`` (importing this package
loads no page module, so ``app.errors`` can use ``app.web.templating`` without a cycle)."""
