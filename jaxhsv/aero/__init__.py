"""jaxhsv.aero."""
