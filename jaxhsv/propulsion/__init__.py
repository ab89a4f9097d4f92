"""jaxhsv.propulsion."""
