# CAN bridge tests (docs/can-protocol.md).
# On the host: the codecs, the bus-load budget and the DBC file, on bytes.
dexphase_add_test(can_codec_test SOURCES can_codec_test.cpp LIBS dexphase::bridge_can)
