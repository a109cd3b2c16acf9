//! Paper step 1: distance filter, voxel grid, RANSAC table removal, clustering.
