# Writes OUT, a C++ file holding the web view's files (server/web_assets.h),
# from SOURCE_DIR. Run at build time by server/CMakeLists.txt:
#   cmake -DSOURCE_DIR=server/web -DOUT=build/.../web_assets_data.cc -P embed_assets.cmake
# Each entry: file, the path it is served at, its content type (all UTF-8 text).
set(assets
  "index.html|/|text/html"
  "app.js|/app.js|text/javascript"
  "app.css|/app.css|text/css")

set(arrays "")
set(table "")
set(n 0)
foreach(entry IN LISTS assets)
  string(REPLACE "|" ";" fields "${entry}")
  list(GET fields 0 file)
  list(GET fields 1 path)
  list(GET fields 2 type)
  file(READ "${SOURCE_DIR}/${file}" hex HEX)
  string(LENGTH "${hex}" hex_length)
  math(EXPR size "${hex_length} / 2")
  string(REGEX REPLACE "([0-9a-f][0-9a-f])" "'\\\\x\\1'," bytes "${hex}")
  string(REGEX REPLACE "(('[^']+',){24})" "\\1\n    " bytes "${bytes}")
  string(APPEND arrays "// ${file}\nconstexpr char kAsset${n}[] = {\n    ${bytes}};\n\n")
  string(APPEND table "    {\"${path}\", \"${type}; charset=utf-8\", {kAsset${n}, ${size}}},\n")
  math(EXPR n "${n} + 1")
endforeach()

file(WRITE "${OUT}.tmp" "// Generated at build time by server/web/embed_assets.cmake from server/web/.\n"
  "#include <cstddef>\n\n#include \"server/web_assets.h\"\n\nnamespace placerec::server {\nnamespace {\n\n"
  "${arrays}}  // namespace\n\nextern const WebAsset kWebAssets[] = {\n${table}};\n"
  "extern const std::size_t kWebAssetCount = ${n};\n\n}  // namespace placerec::server\n")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.tmp")
