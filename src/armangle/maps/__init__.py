"""armangle.maps."""
