shearlab_add_test(dem_tests
  SOURCES physics_test.cpp chain_test.cpp input_test.cpp run_test.cpp chain_growth_test.cpp
    sweep_test.cpp direct_shear_test.cpp golden_test.cpp hertz_test.cpp extremes_test.cpp analyze_test.cpp
    wall_view_test.cpp repose_test.cpp calibrate_test.cpp
  LIBS shearlab::dem shearlab::compare shearlab::piv
  # Simulations of 10-35 s in Release, 1-2.5 min each instrumented: left to
  # the Release run (the sanitizer run takes ctest -LE long).
  LONG DemHertz.QuickDirectShearSceneRunsWithHertzMindlin DirectShear.RestartMidShearReproducesTheUninterruptedCurve
       QuickShear.SeriesReproducesTheGoldenBitForBit DemCli.RunKilledBySigkillAtAnyMomentResumesToTheSameResult
       DemSweepCli.SweepsATinyMatrixResumesACheckpointAndSkipsFinishedRuns
       ChainGrowth.DirectShearSamplesThatCannotBeGrownAreOneLineErrors
       DirectShear.PourThatDoesNotSettleIsAnErrorUnlessTheConfigSaysContinue
       DirectShear.DeadLoadPlatenHoldsTheNormalStressAndMovesWithTheSample
       DirectShear.ReducedPreparationFrictionPacksDenserAndTheCheckpointKeepsIt
       Quick/DirectShearExtremes.*
       Repose.FrictionlessSpheresKeepNoSlopeBeyondTheirPackingsFrictionAngleAndFrictionAndRollingResistanceRaiseIt
       Repose.AResumedRunGivesTheAngleOfTheUninterruptedOne)
# sweep_test reads the figures' pixels.
target_link_libraries(dem_tests PRIVATE ${OpenCV_LIBS})
