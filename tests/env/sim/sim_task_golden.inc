// digests {spec, observations, rewards, flags} per case of sim_task_golden_test.cc, in order
    {0x5a30c27fcc66096eull, 0x9274ace991bd1b85ull, 0x5881ea3688bc7225ull, 0xb9d5c68db2400f25ull},  // none
    {0x0c04e6a4d8c81ea5ull, 0x53399fc44953f432ull, 0x126393f6975a78aaull, 0x8ea7b262285c3c27ull},  // reach
    {0x0c04e6a4d8c81ea5ull, 0xd58835e3ba041b1full, 0x4fc70dd0d86a1db9ull, 0xd2e5be437dd06b27ull},  // reach_shaped
    {0x0c04e6a4d8c81ea5ull, 0xf1783e80a1a21476ull, 0xca07da61ca20543dull, 0xdeaa499da3befcc4ull},  // reach_no_terminate
    {0x5ce87600f2d1ddfeull, 0xb372af8a50c13f7full, 0xe20956309b505364ull, 0xd7b1df76fb46a0a5ull},  // reach_region
    {0x90ac44926241d162ull, 0xb3b99a65367d88f8ull, 0x69a38b789663b583ull, 0xb9d5c68db2400f25ull},  // track_steps
    {0x90ac44926241d162ull, 0x51abaa86b8e8ebe5ull, 0x38da31bef1ccfc51ull, 0xb9d5c68db2400f25ull},  // track_file
