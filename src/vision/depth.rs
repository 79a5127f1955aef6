//! Depth segmentation inside RoS1: floor removal, opening, connected components (RoS2).
