"""armangle.viz."""
