breakup_test_folder(io)
