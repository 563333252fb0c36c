"""Reference agent."""
