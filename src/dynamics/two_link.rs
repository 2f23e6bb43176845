//! (in progress: the plant work replaces this file)
