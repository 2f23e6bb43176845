<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TwoLinkArm" instantiationToken="{1cb5e6ac-8949-2e2c-1245-062d4759437d}" description="The 2-link manipulator of the paper (eq. 37) with its Section 5.2 disturbance and optional sensor noise" generationTool="astsmc-fmu 0.1.0" version="0.1.0" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="TwoLinkArm" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" needsCompletedIntegratorStep="true" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="TwoLinkArm" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="true" providesAdjointDerivatives="true" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="J"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="N.m" unit="N.m"/>
    <Float64Type name="rad" unit="rad"/>
    <Float64Type name="rad/s" unit="rad/s"/>
    <Float64Type name="J" unit="J"/>
    <Float64Type name="kg" unit="kg"/>
    <Float64Type name="m" unit="m"/>
    <Float64Type name="kg.m2" unit="kg.m2"/>
    <Float64Type name="m/s2" unit="m/s2"/>
    <Float64Type name="s" unit="s"/>
    <Float64Type name="rad/s2" unit="rad/s2"/>
    <EnumerationType name="ModelForm" description="Equations of motion of the arm">
      <Item name="consistent" value="1" description="physically consistent form of eq. (37) (see the documentation)"/>
      <Item name="paper_printed" value="2" description="eq. (37) literally as printed in the paper, typos included"/>
    </EnumerationType>
    <EnumerationType name="Disturbance" description="Built-in disturbance torque">
      <Item name="none" value="1" description="no disturbance"/>
      <Item name="paper_5_2" value="2" description="tau_d1 = 8 sin t + 0.5 sin 200 pi t, tau_d2 = 6 cos 2t + 0.5 sin 200 pi t (Section 5.2)"/>
    </EnumerationType>
    <EnumerationType name="Integrator" description="Integration method">
      <Item name="rk4" value="1" description="classical Runge-Kutta 4, ceil(h / max_step) equal sub-steps per communication step"/>
      <Item name="dopri54" value="2" description="adaptive Dormand-Prince 5(4), steps at most dopri_max_step"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model messages: initialization diagnostics such as the gain condition"/>
    <Category name="logStatusWarning" description="Warnings: findings logged with status fmi3Warning by a call that did its job and returns fmi3OK (always passed to the logger)"/>
    <Category name="logStatusError" description="Messages of calls that return fmi3Error (always passed to the logger)"/>
    <Category name="logStatusFatal" description="Messages of calls that return fmi3Fatal (always passed to the logger)"/>
    <Category name="logCalls" description="Every FMI function call with its arguments"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="39" description="Simulation time" causality="independent" variability="continuous" declaredType="s"/>
    <Float64 name="tau" valueReference="0" description="Torque applied at joint i (held over the step)" causality="input" variability="continuous" declaredType="N.m" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="tau_ext" valueReference="2" description="Extra external torque at joint i (held over the step)" causality="input" variability="continuous" declaredType="N.m" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="q" valueReference="4" description="Measured angle of joint i (true + noise)" causality="output" variability="continuous" initial="calculated" declaredType="rad">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="dq" valueReference="6" description="Measured velocity of joint i (true + noise)" causality="output" variability="continuous" initial="calculated" declaredType="rad/s">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="q_true" valueReference="8" description="True angle of joint i" causality="output" variability="continuous" initial="calculated" declaredType="rad">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="dq_true" valueReference="10" description="True velocity of joint i" causality="output" variability="continuous" initial="calculated" declaredType="rad/s">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="energy" valueReference="12" description="Total mechanical energy 1/2 dq' M dq + V of the true state (consistent model)" causality="output" variability="continuous" initial="calculated" declaredType="J"/>
    <Float64 name="m1" valueReference="13" description="Point mass at the end of link 1 (&gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="kg" start="0.5"/>
    <Float64 name="m2" valueReference="14" description="Point mass at the end of link 2 (&gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="kg" start="1.5"/>
    <Float64 name="l1" valueReference="15" description="Length of link 1 (&gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="m" start="1.0"/>
    <Float64 name="l2" valueReference="16" description="Length of link 2 (&gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="m" start="0.8"/>
    <Float64 name="J1" valueReference="17" description="Rotational inertia at joint 1 (&gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="kg.m2" start="5.0"/>
    <Float64 name="J2" valueReference="18" description="Rotational inertia at joint 2 (&gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="kg.m2" start="5.0"/>
    <Float64 name="g" valueReference="19" description="Gravitational acceleration (angles from the horizontal)" causality="parameter" variability="fixed" initial="exact" declaredType="m/s2" start="9.8"/>
    <Float64 name="q0" valueReference="20" description="Initial angle of joint i" causality="parameter" variability="fixed" initial="exact" declaredType="rad" start="0.7 -0.1">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="dq0" valueReference="22" description="Initial velocity of joint i" causality="parameter" variability="fixed" initial="exact" declaredType="rad/s" start="0.0 0.0">
      <Dimension start="2"/>
    </Float64>
    <Enumeration name="model_form" valueReference="24" description="Equations of motion: consistent (default) or as printed in the paper" causality="parameter" variability="fixed" initial="exact" declaredType="ModelForm" start="1"/>
    <Enumeration name="disturbance" valueReference="25" description="Built-in disturbance torque tau_d" causality="parameter" variability="fixed" initial="exact" declaredType="Disturbance" start="2"/>
    <Float64 name="disturbance_scale" valueReference="26" description="Factor applied to the built-in disturbance" causality="parameter" variability="fixed" initial="exact" start="1.0"/>
    <Float64 name="noise_q" valueReference="27" description="Amplitude a of the uniform noise in [-a, a] on each measured angle (&gt;= 0)" causality="parameter" variability="fixed" initial="exact" declaredType="rad" start="0.0"/>
    <Float64 name="noise_dq" valueReference="28" description="Amplitude of the uniform noise on each measured velocity (&gt;= 0)" causality="parameter" variability="fixed" initial="exact" declaredType="rad/s" start="0.0"/>
    <Int32 name="seed" valueReference="29" description="Seed of the noise generator" causality="parameter" variability="fixed" initial="exact" start="0"/>
    <Enumeration name="integrator" valueReference="30" description="Integration method" causality="parameter" variability="fixed" initial="exact" declaredType="Integrator" start="1"/>
    <Float64 name="max_step" valueReference="31" description="Largest rk4 step (&gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="s" start="0.0001"/>
    <Float64 name="dopri_max_step" valueReference="32" description="Largest dopri54 step (&gt; 0)" causality="parameter" variability="fixed" initial="exact" declaredType="s" start="0.001"/>
    <Float64 name="rel_tol" valueReference="33" description="Relative tolerance of dopri54 (the stricter of this and the fmi2SetupExperiment tolerance is used)" causality="parameter" variability="fixed" initial="exact" start="1e-8"/>
    <Float64 name="abs_tol" valueReference="34" description="Absolute tolerance of dopri54, in the state's units (rad, rad/s)" causality="parameter" variability="fixed" initial="exact" start="1e-10"/>
    <Float64 name="der(q)" valueReference="35" description="Time derivative of the angle of joint i (Model Exchange: q is the true state)" causality="local" variability="continuous" initial="calculated" derivative="4" declaredType="rad/s">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="der(dq)" valueReference="37" description="Angular acceleration of joint i (Model Exchange)" causality="local" variability="continuous" initial="calculated" derivative="6" declaredType="rad/s2">
      <Dimension start="2"/>
    </Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies="4" dependenciesKind="constant"/>
    <Output valueReference="6" dependencies="6" dependenciesKind="constant"/>
    <Output valueReference="8" dependencies="4 6" dependenciesKind="dependent dependent"/>
    <Output valueReference="10" dependencies="4 6" dependenciesKind="dependent dependent"/>
    <Output valueReference="12" dependencies="4 6" dependenciesKind="dependent dependent"/>
    <ContinuousStateDerivative valueReference="35" dependencies="6" dependenciesKind="constant"/>
    <ContinuousStateDerivative valueReference="37" dependencies="0 2 4 6" dependenciesKind="dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="4" dependencies="13 14 15 16 17 18 19 20 22 24 25 26 27 28 29 30 31 32 33 34" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="6" dependencies="13 14 15 16 17 18 19 20 22 24 25 26 27 28 29 30 31 32 33 34" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="8" dependencies="13 14 15 16 17 18 19 20 22 24 25 26 27 28 29 30 31 32 33 34" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="10" dependencies="13 14 15 16 17 18 19 20 22 24 25 26 27 28 29 30 31 32 33 34" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="12" dependencies="13 14 15 16 17 18 19 20 22 24 25 26 27 28 29 30 31 32 33 34" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="35" dependencies="13 14 15 16 17 18 19 20 22 24 25 26 27 28 29 30 31 32 33 34" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="37" dependencies="13 14 15 16 17 18 19 20 22 24 25 26 27 28 29 30 31 32 33 34 0 2" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
  </ModelStructure>
</fmiModelDescription>
