<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="JointTrajectory" guid="{b5e240be-ea4b-a09d-5b14-c2681e8222da}" description="Reference position, velocity and acceleration for a 2-joint arm (paper Sections 5.2 and 5.4)" generationTool="astsmc-fmu 0.1.0" version="0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="JointTrajectory" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Profile" description="Family of reference signals">
      <Enumeration>
        <Item name="sinusoid" value="1" description="offset + amplitude sin(2 pi frequency t + phase) (paper, Section 5.2)"/>
        <Item name="exponential" value="2" description="exp_c0 + exp_c1 exp(-exp_rate1 t) + exp_c2 exp(-exp_rate2 t) (paper, Section 5.4)"/>
        <Item name="constant" value="3" description="q_const, zero velocity and acceleration"/>
        <Item name="quintic" value="4" description="rest-to-rest minimum-jerk move from q_start to q_end over [t_start, t_start + duration]"/>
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
    <ScalarVariable name="q_ref[1]" valueReference="0" description="Reference position of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="q_ref[2]" valueReference="1" description="Reference position of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="dq_ref[1]" valueReference="2" description="Reference velocity of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="dq_ref[2]" valueReference="3" description="Reference velocity of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="ddq_ref[1]" valueReference="4" description="Reference acceleration of joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="ddq_ref[2]" valueReference="5" description="Reference acceleration of joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="profile" valueReference="6" description="Which reference profile" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Profile" start="1"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="amplitude[1]" valueReference="7" description="Sinusoid amplitude, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="rad"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="amplitude[2]" valueReference="8" description="Sinusoid amplitude, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.4" unit="rad"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="frequency[1]" valueReference="9" description="Sinusoid frequency, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1" unit="Hz"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="frequency[2]" valueReference="10" description="Sinusoid frequency, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1" unit="Hz"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="phase[1]" valueReference="11" description="Sinusoid phase, joint 1 (pi/2: a cosine)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.5707963267948966" unit="rad"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="phase[2]" valueReference="12" description="Sinusoid phase, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="offset[1]" valueReference="13" description="Sinusoid offset, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="offset[2]" valueReference="14" description="Sinusoid offset, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="exp_c0[1]" valueReference="15" description="Exponential profile: constant term, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.25" unit="rad"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="exp_c0[2]" valueReference="16" description="Exponential profile: constant term, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.25" unit="rad"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="exp_c1[1]" valueReference="17" description="Exponential profile: coefficient of exp(-exp_rate1 t), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1.4" unit="rad"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="exp_c1[2]" valueReference="18" description="Exponential profile: coefficient of exp(-exp_rate1 t), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="exp_c2[1]" valueReference="19" description="Exponential profile: coefficient of exp(-exp_rate2 t), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.35" unit="rad"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="exp_c2[2]" valueReference="20" description="Exponential profile: coefficient of exp(-exp_rate2 t), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="-0.25" unit="rad"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="exp_rate1" valueReference="21" description="Exponential profile: first decay rate" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="exp_rate2" valueReference="22" description="Exponential profile: second decay rate" causality="parameter" variability="fixed" initial="exact">
      <Real start="4.0" unit="1/s"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="q_const[1]" valueReference="23" description="Constant profile: set point of joint 1" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="q_const[2]" valueReference="24" description="Constant profile: set point of joint 2" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="q_start[1]" valueReference="25" description="Quintic profile: start position of joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="q_start[2]" valueReference="26" description="Quintic profile: start position of joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="q_end[1]" valueReference="27" description="Quintic profile: end position of joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="q_end[2]" valueReference="28" description="Quintic profile: end position of joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0" unit="rad"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="t_start" valueReference="29" description="Quintic profile: start time of the move" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" unit="s"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="duration" valueReference="30" description="Quintic profile: duration of the move" causality="parameter" variability="fixed" initial="exact">
      <Real start="5.0" unit="s" min="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="" dependenciesKind=""/>
      <Unknown index="2" dependencies="" dependenciesKind=""/>
      <Unknown index="3" dependencies="" dependenciesKind=""/>
      <Unknown index="4" dependencies="" dependenciesKind=""/>
      <Unknown index="5" dependencies="" dependenciesKind=""/>
      <Unknown index="6" dependencies="" dependenciesKind=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="2" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="3" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="4" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="5" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="6" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
