<?xml version="1.0"?>
<!-- cppcheck's description of the TI C28x data model (C2000 compiler, EABI): sizes in
     16-bit chars. char 16 bits; short and int 16; long 32; long long 64; float 32;
     double 64 under EABI (32 under the older COFF ABI); pointers 32 bits in the large
     memory model. The suite runs the bundles' MISRA check with it. -->
<platform>
  <char_bit>16</char_bit>
  <default-sign>signed</default-sign>
  <sizeof>
    <bool>1</bool>
    <short>1</short>
    <int>1</int>
    <long>2</long>
    <long-long>4</long-long>
    <float>2</float>
    <double>4</double>
    <long-double>4</long-double>
    <pointer>2</pointer>
    <size_t>2</size_t>
    <wchar_t>1</wchar_t>
  </sizeof>
</platform>
