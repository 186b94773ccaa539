"""armangle.search."""
