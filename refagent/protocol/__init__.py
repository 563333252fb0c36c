"""Protocol core: sans-IO."""
