"""Reading a run: connected components of the target, removed material, and the
crater, contact and mechanism measures of the summary."""
