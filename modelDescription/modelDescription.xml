<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="NoseGearShimmy" guid="{80293cbe-cc3e-697e-f702-adc65a31777d}" description="Aircraft nose-landing-gear shimmy: torsional gear with Somieski, von Schlippe or Magic Formula tyre" version="0.1.0" generationTool="nose-gear-shimmy 0.1.0" generationDateAndTime="2026-01-01T00:00:00Z" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="NoseGearShimmy" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="1" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="1/rad">
      <BaseUnit rad="-1"/>
    </Unit>
    <Unit name="m/rad">
      <BaseUnit m="1" rad="-1"/>
    </Unit>
    <Unit name="N/m2">
      <BaseUnit kg="1" m="-1" s="-2"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.m/rad2">
      <BaseUnit kg="1" m="2" s="-2" rad="-2"/>
    </Unit>
    <Unit name="N.m/rad3">
      <BaseUnit kg="1" m="2" s="-2" rad="-3"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="State changes and informative messages"/>
    <Category name="logStatusWarning" description="Messages with status fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages with status fmi2Discard (a step that could not be completed)"/>
    <Category name="logStatusError" description="Messages with status fmi2Error (invalid arguments, illegal call sequence)"/>
    <Category name="logStatusFatal" description="Messages with status fmi2Fatal (internal errors)"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" tolerance="0.000000003" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="V" valueReference="0" description="Forward (taxi) speed, &gt;= 0" causality="input" variability="continuous">
      <Real unit="m/s" min="0" start="30"/>
    </ScalarVariable>
    <ScalarVariable name="Fz" valueReference="1" description="Vertical load on the wheel, &gt;= 0" causality="input" variability="continuous">
      <Real unit="N" min="0" max="10000000" start="9000"/>
    </ScalarVariable>
    <ScalarVariable name="psi" valueReference="2" description="Yaw (torsion) angle of the gear about the swivel axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="psiDot" valueReference="3" description="Yaw rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="4" description="Lateral tyre deflection at the front contact point (y1)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="alpha" valueReference="5" description="Slip angle y1/sigma" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="Fy" valueReference="6" description="Tyre side force" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="Mz" valueReference="7" description="Tyre self-aligning moment" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="Ms" valueReference="8" description="Tyre moment about the swivel axis Ms = Mz - e Fy" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="Md" valueReference="9" description="Tyre damping moment Md = -(kappa/max(V, vMin)) a^2 cFalpha Fz (psiDot + yawRate)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="s" valueReference="10" description="Distance rolled since the start" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="FxAirframe" valueReference="11" description="The gear's force on the airframe at the swivel point, airframe longitudinal axis: -Fy sin(psi)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="FyAirframe" valueReference="12" description="The gear's force on the airframe at the swivel point, airframe lateral axis: Fy cos(psi)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="MzAirframe" valueReference="13" description="The gear's yaw moment on the airframe about the swivel axis: c (psiDot - der(steeringAngle)) + k(psi - steeringAngle) - steeringTorque" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="vLat" valueReference="14" description="Lateral velocity of the swivel point, airframe axes, positive toward the side a positive psi turns the wheel's heading" causality="input" variability="continuous">
      <Real unit="m/s" min="-1000" max="1000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="yawRate" valueReference="15" description="Airframe yaw rate, positive in the sense of psi" causality="input" variability="continuous">
      <Real unit="rad/s" min="-100" max="100" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="steeringAngle" valueReference="16" description="Steering angle commanded at the steering collar, relative to the airframe" causality="input" variability="continuous">
      <Real unit="rad" min="-3.141592653589793" max="3.141592653589793" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="steeringTorque" valueReference="17" description="External torque on the gear about the swivel axis (steering actuator, shimmy damper)" causality="input" variability="continuous">
      <Real unit="N.m" min="-1000000000" max="1000000000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tyreModel" valueReference="100" description="Tyre model: 1 = Somieski (nonlinear), 2 = von Schlippe (stretched string with delay), 3 = Magic Formula (Pacejka, smooth)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="3" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="vonSchlippeKinematics" valueReference="101" description="von Schlippe contact-point signs: 1 = as published, 2 = kinematically consistent" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="2" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="a" valueReference="102" description="Half contact length of the tyre" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0001" max="2" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="sigma" valueReference="103" description="Tyre relaxation length" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.0001" max="5" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="e" valueReference="104" description="Caster (mechanical trail)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="m" min="-2" max="2" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="c" valueReference="105" description="Structural torsional damping" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m.s/rad" min="0" max="1000000000" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="Iz" valueReference="106" description="Yaw moment of inertia about the swivel axis" causality="parameter" variability="tunable" initial="exact">
      <Real unit="kg.m2" min="0.000001" max="1000000000" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="cFalpha" valueReference="107" description="Side-force slope coefficient c_Falpha" causality="parameter" variability="tunable" initial="exact">
      <Real unit="1/rad" min="0" max="1000000" start="20"/>
    </ScalarVariable>
    <ScalarVariable name="cMalpha" valueReference="108" description="Aligning-moment slope coefficient c_Malpha" causality="parameter" variability="tunable" initial="exact">
      <Real unit="m/rad" min="-1000000" max="1000000" start="-2"/>
    </ScalarVariable>
    <ScalarVariable name="alphaF" valueReference="109" description="Somieski side-force saturation slip angle" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" displayUnit="deg" min="0.0001" max="1.5707963267948966" start="0.08726646259971647"/>
    </ScalarVariable>
    <ScalarVariable name="alphaM" valueReference="110" description="Somieski aligning-moment cut-off slip angle" causality="parameter" variability="tunable" initial="exact">
      <Real unit="rad" displayUnit="deg" min="0.0001" max="1.5707963267948966" start="0.17453292519943295"/>
    </ScalarVariable>
    <ScalarVariable name="cvs" valueReference="111" description="von Schlippe string foundation stiffness c_vs" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N/m2" min="0" max="1000000000000" start="1241100"/>
    </ScalarVariable>
    <ScalarVariable name="b0" valueReference="112" description="Torsional stiffness polynomial, constant term" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m" min="-1000000000000" max="1000000000000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="b1" valueReference="113" description="Torsional stiffness polynomial, linear term" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/rad" min="-1000000000000" max="1000000000000" start="85994"/>
    </ScalarVariable>
    <ScalarVariable name="b2" valueReference="114" description="Torsional stiffness polynomial, quadratic term" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/rad2" min="-1000000000000" max="1000000000000" start="7"/>
    </ScalarVariable>
    <ScalarVariable name="b3" valueReference="115" description="Torsional stiffness polynomial, cubic (hardening) term" causality="parameter" variability="tunable" initial="exact">
      <Real unit="N.m/rad3" min="-1000000000000" max="1000000000000" start="88986"/>
    </ScalarVariable>
    <ScalarVariable name="kappa" valueReference="116" description="Tyre damping coefficient in M_d = -(kappa/V) a^2 cFalpha Fz psiDot" causality="parameter" variability="tunable" initial="exact">
      <Real min="0" max="100" start="0.15"/>
    </ScalarVariable>
    <ScalarVariable name="vMin" valueReference="117" description="Speed below which the tyre damping moment uses vMin instead of V (regularises 1/V at standstill)" causality="parameter" variability="tunable" initial="exact">
      <Real unit="m/s" min="0.001" max="100" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="psi0" valueReference="118" description="Initial yaw angle" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-1.5707963267948966" max="1.5707963267948966" start="0.017453292519943295"/>
    </ScalarVariable>
    <ScalarVariable name="psiDot0" valueReference="119" description="Initial yaw rate" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" min="-10000" max="10000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y0" valueReference="120" description="Initial lateral tyre deflection at the front contact point" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="-10" max="10" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tolerance" valueReference="121" description="Relative error tolerance of the adaptive integrator" causality="parameter" variability="fixed" initial="exact">
      <Real min="0.00000000000001" max="0.01" start="0.000000003"/>
    </ScalarVariable>
    <ScalarVariable name="mfCy" valueReference="122" description="Magic Formula side-force shape factor C_y (peak c_Falpha Fz alphaF and slope c_Falpha Fz are kept)" causality="parameter" variability="tunable" initial="exact">
      <Real min="1" max="2" start="1.3"/>
    </ScalarVariable>
    <ScalarVariable name="mfEy" valueReference="123" description="Magic Formula side-force curvature factor E_y" causality="parameter" variability="tunable" initial="exact">
      <Real min="-10" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mfCz" valueReference="124" description="Magic Formula aligning-moment shape factor C_z (peak c_Malpha Fz alphaM/pi and slope c_Malpha Fz are kept)" causality="parameter" variability="tunable" initial="exact">
      <Real min="1" max="3" start="2.4"/>
    </ScalarVariable>
    <ScalarVariable name="mfEz" valueReference="125" description="Magic Formula aligning-moment curvature factor E_z" causality="parameter" variability="tunable" initial="exact">
      <Real min="-10" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="maxEvaluationsPerStep" valueReference="126" description="Most right-hand-side evaluations one DoStep may use, however long the step: the per-call work ceiling (the default is about 2 s of work on the reference machine); a step that needs more ends early (FMI 3.0 with earlyReturnAllowed) or is discarded" causality="parameter" variability="tunable" initial="exact">
      <Real min="1000" max="1000000000000000" start="40000000"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies="16 17"/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies="2"/>
      <Unknown index="8" dependencies="2"/>
      <Unknown index="9" dependencies="2"/>
      <Unknown index="10" dependencies="1 2 16 17"/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies="2"/>
      <Unknown index="13" dependencies="2"/>
      <Unknown index="14" dependencies="16 17 18"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="37"/>
      <Unknown index="4" dependencies="38"/>
      <Unknown index="5" dependencies="39"/>
      <Unknown index="6" dependencies="22 39"/>
      <Unknown index="7" dependencies="2 19 20 21 22 23 26 28 30 37 39 41 42"/>
      <Unknown index="8" dependencies="2 19 20 21 22 23 27 29 30 37 39 43 44"/>
      <Unknown index="9" dependencies="2 19 20 21 22 23 26 27 28 29 30 37 39 41 42 43 44"/>
      <Unknown index="10" dependencies="1 2 21 26 35 36 38"/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies="2 19 20 21 22 23 26 28 30 37 39 41 42"/>
      <Unknown index="13" dependencies="2 19 20 21 22 23 26 28 30 37 39 41 42"/>
      <Unknown index="14" dependencies="17 18 24 31 32 33 34 37 38"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
