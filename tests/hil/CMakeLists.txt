# hil/: sessions, handshake, watchdogs, the real-time loop, on in-process links
dexphase_add_test(hil_core_test SOURCES hil_core_test.cpp LIBS dexphase::hil LABEL hil)
