"""File formats: read and write, built on core.model."""
