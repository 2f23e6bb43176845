<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TwoLinkArm" guid="{1cb5e6ac-8949-2e2c-1245-062d4759437d}" description="The 2-link manipulator of the paper (eq. 37) with its Section 5.2 disturbance and optional sensor noise" generationTool="astsmc-fmu 0.1.0" version="0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="TwoLinkArm" needsExecutionTool="false" completedIntegratorStepNotNeeded="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <CoSimulation modelIdentifier="TwoLinkArm" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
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
    <SimpleType name="ModelForm" description="Equations of motion of the arm">
      <Enumeration>
        <Item name="consistent" value="1" description="physically consistent form of eq. (37) (see the documentation)"/>
        <Item name="paper_printed" value="2" description="eq. (37) literally as printed in the paper, typos included"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Disturbance" description="Built-in disturbance torque">
      <Enumeration>
        <Item name="none" value="1" description="no disturbance"/>
        <Item name="paper_5_2" value="2" description="tau_d1 = 8 sin t + 0.5 sin 200 pi t, tau_d2 = 6 cos 2t + 0.5 sin 200 pi t (Section 5.2)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Integrator" description="Integration method">
      <Enumeration>
        <Item name="rk4" value="1" description="classical Runge-Kutta 4, ceil(h / max_step) equal sub-steps per communication step"/>
        <Item name="dopri54" value="2" description="adaptive Dormand-Prince 5(4), steps at most dopri_max_step"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model messages: initialization diagnostics such as the gain condition"/>
    <Category name="logStatusWarning" description="Warnings: findings logged with status fmi2Warning by a call that did its job and returns fmi2OK (always passed to the logger)"/>
    <Category name="logStatusError" description="Messages of calls that return fmi2Error (always passed to the logger)"/>
    <Category name="logStatusFatal" description="Messages of calls that return fmi2Fatal (always passed to the logger)"/>
    <Category name="logCalls" description="Every FMI function call with its arguments"/>
    <Category name="logAll" description="All of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="tau[1]" valueReference="0" description="Torque applied at joint 1 (held over the step)" causality="input" variability="continuous">
      <Real start="0.0" unit="N.m"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="tau[2]" valueReference="1" description="Torque applied at joint 2 (held over the step)" causality="input" variability="continuous">
      <Real start="0.0" unit="N.m"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="tau_ext[1]" valueReference="2" description="Extra external torque at joint 1 (held over the step)" causality="input" variability="continuous">
      <Real start="0.0" unit="N.m"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="tau_ext[2]" valueReference="3" description="Extra external torque at joint 2 (held over the step)" causality="input" variability="continuous">
      <Real start="0.0" unit="N.m"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="q[1]" valueReference="4" description="Measured angle of joint 1 (true + noise)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="q[2]" valueReference="5" description="Measured angle of joint 2 (true + noise)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="dq[1]" valueReference="6" description="Measured velocity of joint 1 (true + noise)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="dq[2]" valueReference="7" description="Measured velocity of joint 2 (true + noise)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="q_true[1]" valueReference="8" description="True angle of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="q_true[2]" valueReference="9" description="True angle of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="dq_true[1]" valueReference="10" description="True velocity of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="dq_true[2]" valueReference="11" description="True velocity of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="energy" valueReference="12" description="Total mechanical energy 1/2 dq' M dq + V of the true state (consistent model)" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="m1" valueReference="13" description="Point mass at the end of link 1 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="kg"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="m2" valueReference="14" description="Point mass at the end of link 2 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.5" unit="kg"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="l1" valueReference="15" description="Length of link 1 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0" unit="m"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="l2" valueReference="16" description="Length of link 2 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8" unit="m"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="J1" valueReference="17" description="Rotational inertia at joint 1 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="5.0" unit="kg.m2"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="J2" valueReference="18" description="Rotational inertia at joint 2 (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="5.0" unit="kg.m2"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="g" valueReference="19" description="Gravitational acceleration (angles from the horizontal)" causality="parameter" variability="fixed" initial="exact">
      <Real start="9.8" unit="m/s2"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="q0[1]" valueReference="20" description="Initial angle of joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.7" unit="rad"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="q0[2]" valueReference="21" description="Initial angle of joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="-0.1" unit="rad"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="dq0[1]" valueReference="22" description="Initial velocity of joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="dq0[2]" valueReference="23" description="Initial velocity of joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="model_form" valueReference="24" description="Equations of motion: consistent (default) or as printed in the paper" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="ModelForm" start="1"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="disturbance" valueReference="25" description="Built-in disturbance torque tau_d" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Disturbance" start="2"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="disturbance_scale" valueReference="26" description="Factor applied to the built-in disturbance" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="noise_q" valueReference="27" description="Amplitude a of the uniform noise in [-a, a] on each measured angle (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="noise_dq" valueReference="28" description="Amplitude of the uniform noise on each measured velocity (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="rad/s"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="seed" valueReference="29" description="Seed of the noise generator" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="integrator" valueReference="30" description="Integration method" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Integrator" start="1"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="max_step" valueReference="31" description="Largest rk4 step (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0001" unit="s"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="dopri_max_step" valueReference="32" description="Largest dopri54 step (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.001" unit="s"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="rel_tol" valueReference="33" description="Relative tolerance of dopri54 (the stricter of this and the fmi2SetupExperiment tolerance is used)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e-8"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="abs_tol" valueReference="34" description="Absolute tolerance of dopri54, in the state's units (rad, rad/s)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e-10"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="der(q[1])" valueReference="35" description="Time derivative of the angle of joint 1 (Model Exchange: q is the true state)" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s" derivative="5"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="der(q[2])" valueReference="36" description="Time derivative of the angle of joint 2 (Model Exchange: q is the true state)" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s" derivative="6"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="der(dq[1])" valueReference="37" description="Angular acceleration of joint 1 (Model Exchange)" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="7"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="der(dq[2])" valueReference="38" description="Angular acceleration of joint 2 (Model Exchange)" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="8"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="5" dependenciesKind="constant"/>
      <Unknown index="6" dependencies="6" dependenciesKind="constant"/>
      <Unknown index="7" dependencies="7" dependenciesKind="constant"/>
      <Unknown index="8" dependencies="8" dependenciesKind="constant"/>
      <Unknown index="9" dependencies="5 6 7 8" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="10" dependencies="5 6 7 8" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="11" dependencies="5 6 7 8" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies="5 6 7 8" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies="5 6 7 8" dependenciesKind="dependent dependent dependent dependent"/>
    </Outputs>
    <Derivatives>
      <Unknown index="36" dependencies="7" dependenciesKind="constant"/>
      <Unknown index="37" dependencies="8" dependenciesKind="constant"/>
      <Unknown index="38" dependencies="1 2 3 4 5 6 7 8" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="39" dependencies="1 2 3 4 5 6 7 8" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="5" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="6" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="7" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="8" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="9" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="10" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="11" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="36" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="37" dependencies="14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="38" dependencies="1 2 3 4 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="39" dependencies="1 2 3 4 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
