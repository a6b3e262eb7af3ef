"""The particle's shape: polygons (area, centroid, inertia, pose), the built-in shapes,
and the silhouette tool that turns an image into corner vertices."""
