//! Physics validation in rapier3d: a two-finger gripper from URDF executes a
//! planned grasp; the outcome is measured.
