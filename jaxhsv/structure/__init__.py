"""jaxhsv.structure."""
