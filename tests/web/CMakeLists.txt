# The web view in headless Chromium (Debian's chromium, scripts/setup.sh)
# against a real placerec-server: label "browser", in the default run; it
# skips with a message when chromium or the shared photos are absent.
placerec_add_test(browser_test SOURCES browser_test.cc cdp_browser.cc LABEL browser
  LIBS placerec_server_test_support protobuf::libprotobuf opencv_imgcodecs)
add_dependencies(browser_test placerec-server)
