//! Encoders and pictures: SVG/PNG plots, NPY arrays. (Being written.)
