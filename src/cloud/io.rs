//! Point-cloud files: PLY, PCD, XYZ (filled by the cloud-IO work).
