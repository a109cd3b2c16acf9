//! Simulated depth cameras that ray-cast the scene into point clouds.
