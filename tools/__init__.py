"""Scripts run by hand (calibrations, sample makers, the docs generators); a package so the
tests can import the docs tools (``tools.doc_runs``, ``tools.make_cli_docs``)."""
