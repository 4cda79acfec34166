breakup_test_folder(engine)
