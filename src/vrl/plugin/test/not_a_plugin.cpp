// A shared library that is not a vrl plugin, for the loader's test.
extern "C" int not_a_vrl_plugin() { return 0; }
