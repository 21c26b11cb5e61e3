"""Software in the loop: the wire between ecoacc's nodes (planner, ACC, vehicle interface, traffic).

The wire only, for now (docs/sil.md):

- :mod:`ecoacc.sil.messages`: the typed, versioned messages (ego state, radar, SPaT, reference,
  command, heartbeat), each stamped with the simulation clock and the wall clock, as compact
  deterministic JSON with a JSON Schema;
- :mod:`ecoacc.sil.bus`: an Eclipse Zenoh session on localhost with per-topic counters (received,
  dropped, malformed) and latency;
- :mod:`ecoacc.sil.can`: the CAN frames of ``data/can/ecoacc.dbc`` (cantools over python-can) with
  rolling counter and CRC, a receive timeout, a candump logger, and a gateway that carries a CAN
  channel over Zenoh between processes;
- :mod:`ecoacc.sil.recording`: MCAP recordings (JSON, one channel per topic) that Foxglove opens.

Zenoh, cantools, python-can and mcap are the optional ``sil`` extra; each is imported inside the
function that needs it, so importing this package needs none of them.
"""
