//! Cost model (Table 3, (21a), (21b), (22)) and special-processor simulation.
#![deny(missing_docs)]
