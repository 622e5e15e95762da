"""The report's sections, one module per model kind: :mod:`.brake` (the paper's brake
parameters) and :mod:`.family` (a speed family such as a model file), with the pieces both
share in :mod:`.common`. Each module's ``SECTIONS`` lists its sections in order; a section
takes the shared :class:`~brakectl.report.inputs.ReportInputs` and returns its part."""
