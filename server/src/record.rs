//! Rerun recordings (.rrd) of a run: the same content as the live stream.
