# The keystore and the grants table (no DDS); checked beside OpenSSL's own `openssl smime -verify`.
marc_add_gtest(marc_unit_security LABEL unit SOURCES keystore_test.cpp grants_test.cpp LIBS marc::security)
