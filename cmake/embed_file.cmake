# Turns a file into a C++ source defining `const char NAME[]` and `const std::size_t NAME_SIZE`
# (run at build time: cmake -DIN=... -DOUT=... -DNAME=... -P embed_file.cmake), so that a binary
# carries its page without reading files at run time.
file(READ "${IN}" hex HEX)
string(LENGTH "${hex}" n)
math(EXPR size "${n} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
string(REGEX REPLACE "(0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,0x..,)" "\\1\n" bytes "${bytes}")
file(WRITE "${OUT}.tmp" "// Generated from ${IN} by cmake/embed_file.cmake; do not edit.\n#include <cstddef>\nextern const char ${NAME}[];\nextern const std::size_t ${NAME}Size;\nconst char ${NAME}[] = {\n${bytes}0x00};\nconst std::size_t ${NAME}Size = ${size};\n")
file(RENAME "${OUT}.tmp" "${OUT}")
