"""The certified engines below the stability front doors: the Hurwitz count, the interval
scan, the reduced path, divergences, the CasADi crossing solver and curve tracer, and the
table that picks an engine (docs/architecture.md)."""
