//! Discrete element model of a granular bed (being written).
