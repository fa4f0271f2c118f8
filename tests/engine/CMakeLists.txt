bsac_test(cli_test cli_test.cc engine)
