"""Interface-level services: one computation behind a page, the API and the logbook."""
